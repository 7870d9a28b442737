"""The CasADi functions a model's generated C came from, derived once and kept in ``build/``.

``fbm generate`` saves them (CasADi's own serialisation) under the code digest of the C it wrote;
the analysis, the bench and the tests load them from there instead of deriving again (the bridge
and the whole derivation: about 8 s for jemrms_sfa). A model without generated code, or with a
digest the cache has not seen, is derived and the result kept for the next caller.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import casadi as ca

from ..paths import BUILD_DIR
from .compiled import load_manifest

CACHE_DIR = BUILD_DIR / "derived"


def cache_folder(name, code_digest):
    """Where the functions of model ``name`` with that code digest are kept."""
    return CACHE_DIR / f"{name}-{code_digest.split(':')[-1][:16]}"


#: Entries kept per model: the newest ones (a regeneration leaves the previous digest behind).
KEEP = 3


def _prune(folder):
    name = folder.name.rsplit("-", 1)[0]
    entries = sorted(folder.parent.glob(f"{name}-*"), key=lambda p: p.stat().st_mtime, reverse=True)
    for old in [e for e in entries if e.is_dir() and not e.name.startswith(".")][KEEP:]:
        shutil.rmtree(old, ignore_errors=True)


def save_functions(functions, folder):
    """Save ``{term: casadi.Function}`` into ``folder`` as a whole (written beside, then renamed);
    older entries of the same model beyond :data:`KEEP` are removed."""
    folder = Path(folder)
    if folder.is_dir():
        return
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=folder.parent, prefix=f".{folder.name}-"))
    try:
        for term, f in functions.items():
            f.save(str(staging / f"{term}.casadi"))
        os.rename(staging, folder)
    except OSError:
        if not folder.is_dir():  # not a second writer that got there first
            raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    _prune(folder)


def load_functions(folder):
    """``{term: casadi.Function}`` from a folder written by :func:`save_functions`."""
    return {p.stem: ca.Function.load(str(p)) for p in sorted(Path(folder).glob("*.casadi"))}


def derived_functions(model, generated=None):
    """Every generated function of ``model`` as CasADi SX functions (before code generation).

    Parameters
    ----------
    model : RobotModel
    generated : Path, optional
        The folder of its generated C (``generated/<model>/`` by default): its manifest's code
        digest names the cache entry.
    """
    from ..derive import derive_model

    try:
        digest = load_manifest(model.name, generated)["code_digest"]
    except (FileNotFoundError, KeyError):
        return derive_model(model)
    folder = cache_folder(model.name, digest)
    if folder.is_dir():
        return load_functions(folder)
    functions = derive_model(model)
    save_functions(functions, folder)
    return functions
