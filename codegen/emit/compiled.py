"""Load a model's generated functions from its built shared library (``casadi.external``)."""

from __future__ import annotations

import json
from pathlib import Path

import casadi as ca

from ..errors import BridgeError
from ..paths import REPO_ROOT, generated_dir


def load_manifest(name, folder=None):
    """Read ``generated/<name>/manifest.json`` (or ``folder/manifest.json``).

    Raises
    ------
    FileNotFoundError
        The model has not been generated (run ``make generate``).
    """
    path = (Path(folder) if folder else generated_dir(name)) / "manifest.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist; run `make generate`")
    return json.loads(path.read_text())


def load_compiled(name, folder=None, library=None):
    """Every generated function of model ``name``, loaded from the built shared library.

    Parameters
    ----------
    name : str
        The model name.
    folder : Path, optional
        Where its manifest is; ``generated/<name>/`` by default.
    library : Path, optional
        The shared library; the manifest's ``library`` by default.

    Returns
    -------
    dict of str to casadi.Function
        Keyed by the term (``mass``, ``detA``, ...), each a ``casadi.external``.

    Raises
    ------
    BridgeError
        The library has not been built (run ``make runtime``).
    """
    manifest = load_manifest(name, folder)
    library = Path(library) if library else REPO_ROOT / manifest["library"]
    if not library.is_file():
        raise BridgeError(f"{library} is not built; run `make runtime`")
    prefix = f"{name}_"
    return {f["name"][len(prefix):]: ca.external(f["name"], str(library)) for f in manifest["functions"]}
