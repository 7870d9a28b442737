"""Where things live in the repository: one place for every path the tools use."""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
MODELS_DIR = REPO_ROOT / "models"
GENERATED_DIR = REPO_ROOT / "generated"
BUILD_DIR = REPO_ROOT / "build"
OUT_DIR = REPO_ROOT / "out"
BRIDGE_SOURCE = REPO_ROOT / "codegen" / "derive" / "bridge" / "pin_casadi_bridge.cpp"
BRIDGE_EXE = BUILD_DIR / "bridge" / "pin_casadi_bridge"


def relative(path):
    """Return ``path`` as written into generated files: never absolute.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    str
        The path relative to the repository root for a file inside it; for a file elsewhere
        (a model kept outside the repository) its folder and file name.
    """
    p = Path(path).resolve()
    if p.is_relative_to(REPO_ROOT):
        return p.relative_to(REPO_ROOT).as_posix()
    return f"{p.parent.name}/{p.name}"


def shown(path):
    """``path`` for a message: relative to the repository root for a file inside it, absolute
    elsewhere (unlike :func:`relative`, a path the reader can open)."""
    p = Path(path).resolve()
    return p.relative_to(REPO_ROOT).as_posix() if p.is_relative_to(REPO_ROOT) else str(p)


def model_dir(name):
    """Return the folder of model ``name`` under ``models/``."""
    return MODELS_DIR / name


def discover_models(models_dir=MODELS_DIR):
    """Names of the models in ``models/``: every folder holding a ``model.toml``, sorted."""
    return sorted(p.parent.name for p in Path(models_dir).glob("*/model.toml"))


def generated_dir(name):
    """Return the folder of the generated C for model ``name``."""
    return GENERATED_DIR / name


def library_path(name, kind="shared"):
    """Return the built library of model ``name`` (``kind`` is 'shared' or 'static')."""
    suffix = {"shared": ".so", "static": ".a"}[kind]
    return BUILD_DIR / name / f"lib{name}{suffix}"
