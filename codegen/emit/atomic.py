"""Replacing a folder of files or one file as a whole, and a lock against a second writer.

A generated folder is a set of files that belong together (the C, its headers, the manifest
that Make takes as the stamp), so it is never updated file by file: the new tree is written
beside the old one and swapped in. On Linux the swap is one ``renameat2(RENAME_EXCHANGE)``
call, so at every moment the destination is the old tree or the new one, whole. Where that
call is missing, the old tree is first renamed aside to ``<name>.old`` and :func:`recover_tree`
puts it back if the process died between the two renames.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import filecmp
import os
import shutil
from pathlib import Path

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _renameat2():
    try:
        f = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    f.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    f.restype = ctypes.c_int
    return f


def _aside(destination):
    return destination.with_name(destination.name + ".old")


def same_tree(a, b):
    """Whether two folders hold the same file names with the same bytes (one level deep)."""
    a, b = Path(a), Path(b)
    if not a.is_dir() or not b.is_dir():
        return False
    names = sorted(p.name for p in a.iterdir())
    if names != sorted(p.name for p in b.iterdir()):
        return False
    return all((a / n).is_file() and (b / n).is_file() and filecmp.cmp(a / n, b / n, shallow=False)
               for n in names)


def recover_tree(destination):
    """Put back a tree left aside by an interrupted :func:`replace_tree` (fallback path only)."""
    destination, aside = Path(destination), _aside(Path(destination))
    if aside.is_dir():
        if destination.exists():
            shutil.rmtree(aside)
        else:
            os.rename(aside, destination)


def _sync(path):
    """Flush a file's or a folder's data and entries to the disk (a rename is only as durable
    as what it names)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def replace_tree(staging, destination):
    """Move the folder ``staging`` to ``destination``, replacing what is there as a whole.

    Both must be on the same file system. ``staging`` is gone afterwards. Its files are flushed
    to the disk first, so that after a power loss the destination is not a tree of empty files.
    """
    staging, destination = Path(staging), Path(destination)
    for path in [*staging.iterdir(), staging]:
        _sync(path)
    _replace(staging, destination)
    _sync(destination.parent)


def _replace(staging, destination):
    if not destination.exists():
        os.rename(staging, destination)
        return
    exchange = _renameat2()
    if exchange is not None and exchange(_AT_FDCWD, os.fsencode(staging), _AT_FDCWD,
                                         os.fsencode(destination), _RENAME_EXCHANGE) == 0:
        shutil.rmtree(staging)  # it holds the old tree now
        return
    aside = _aside(destination)
    shutil.rmtree(aside, ignore_errors=True)
    os.rename(destination, aside)
    os.rename(staging, destination)
    shutil.rmtree(aside)


@contextlib.contextmanager
def exclusive(lock_file):
    """Hold an exclusive lock on ``lock_file`` (created if missing) for the ``with`` block: a
    second writer waits until the first is done."""
    lock_file = Path(lock_file)
    lock_file.parent.mkdir(parents=True, exist_ok=True)
    with open(lock_file, "a") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


def write_file(path, write, mode="w"):
    """Write a file whole or not at all: ``write(f)`` on ``<path>.partial`` (opened with
    ``mode``, ``"w"`` for UTF-8 text or ``"wb"``), renamed over ``path`` when complete; on any
    failure (a full disk, an interruption) the partial file is removed and ``path`` is left as
    it was.

    Raises
    ------
    OSError
        The file cannot be written; its ``filename`` is ``path``.
    """
    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    try:
        with open(partial, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as f:
            write(f)
        os.rename(partial, path)
    except OSError as e:
        partial.unlink(missing_ok=True)
        raise OSError(e.errno, e.strerror, str(path)) from e
    except BaseException:
        partial.unlink(missing_ok=True)
        raise


def write_text(path, text):
    """Write ``text`` (UTF-8) to ``path`` whole or not at all (:func:`write_file`)."""
    write_file(path, lambda f: f.write(text))


def save_figure(fig, path, **options):
    """``fig.savefig`` into ``path`` whole or not at all (:func:`write_file`), the format from
    the file's suffix."""
    path = Path(path)
    write_file(path, lambda f: fig.savefig(f, format=path.suffix[1:], **options), mode="wb")
