"""Replacing a folder of files as a whole, a lock against a second writer, and one file written whole.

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


def replace_tree(staging, destination):
    """Move the folder ``staging`` to ``destination``, replacing what is there as a whole.

    Both must be on the same file system. ``staging`` is gone afterwards.
    """
    staging, destination = Path(staging), Path(destination)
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


def write_file(path, write):
    """Write one file whole: ``write(temporary_path)`` fills a temporary file beside ``path``
    (same suffix, so writers that pick a format by it work), which is then renamed onto it; on a
    failure the temporary file is removed and ``path`` is left as it was."""
    import tempfile

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # an ordinary file's mode, not mkstemp's 0600
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
