"""Singularity maps: ``det A``, its row-normalised form and the reaction margin (the generated
``<model>_measures``) over a grid of postures, two actuated joints over a full turn and every
other coordinate at the model's start posture, computed in batches with the compiled C on the
Dask engine (:mod:`codegen.sim.engine`).
"""

from __future__ import annotations

import functools
import tomllib
from pathlib import Path

import numpy as np

from ..emit.atomic import save_figure, write_file
from ..errors import ModelFileError
from ..model import load_model
from ..paths import OUT_DIR, relative
from .engine import run_tasks

#: The file of a model folder that names the two actuated joints of its map (``joints = [a, b]``);
#: without it the map takes the model's last two actuated joints.
MAP_FILE = "singularity_map.toml"
#: The outputs of ``measures`` kept (names of the generated function's outputs).
MEASURES = ("detA", "hadamard", "margin")


@functools.lru_cache(maxsize=None)
def _measures(model_name, count):
    """``measures`` of the compiled library, mapped over ``count`` postures (one per column)."""
    from ..emit.compiled import load_compiled

    return load_compiled(model_name)["measures"].map(count)


def evaluate_batch(task):
    """The measures at a batch of postures (on a worker): ``{name: array}``."""
    model_name, postures = task
    f = _measures(model_name, postures.shape[0])
    out = f(q_all=postures.T)
    return {name: np.asarray(out[name], float).ravel() for name in MEASURES}


def map_joints(model):
    """The two joints of a model's map (its :data:`MAP_FILE`, else its last two actuated joints)
    and their indices in ``q_all``.

    Raises
    ------
    ModelFileError
        The file is not TOML, or ``joints`` is not two different actuated joints of the model.
    """
    path = model.model_file.parent / MAP_FILE
    names = tuple(model.actuated_joints[-2:])
    if path.is_file():
        try:
            doc = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
            raise ModelFileError(f"{relative(path)}: not a TOML file: {e}") from e
        names = doc.get("joints")
        if (set(doc) != {"joints"} or not isinstance(names, list) or len(names) != 2 or len(set(names)) != 2
                or not set(names) <= set(model.actuated_joints)):
            raise ModelFileError(f"{relative(path)}: expected only `joints = [a, b]`, two different actuated "
                                 f"joints of {model.name} ({', '.join(model.actuated_joints)}); got {doc!r}")
        names = tuple(names)
    return names, [model.k + model.actuated_joints.index(n) for n in names]


def postures(model, samples):
    """The grid: every coordinate at the start posture, the two map joints over [-pi, pi)."""
    _, index = map_joints(model)
    axis = np.linspace(-np.pi, np.pi, samples, endpoint=False)
    a, b = np.meshgrid(axis, axis, indexing="ij")
    q = np.tile(model.q_rest, (a.size, 1))
    q[:, index[0]], q[:, index[1]] = a.ravel(), b.ravel()
    return axis, q


def singularity_map(model_name, client, samples=201, batch=4096, progress=True):
    """The map of a model: the grid's axis and the measures on it (``samples x samples`` each)."""
    model = load_model(model_name)
    axis, q = postures(model, samples)
    tasks = [(model.name, q[i:i + batch]) for i in range(0, len(q), batch)]

    def failed(task, message):
        raise RuntimeError(f"{model.name}: a batch of the singularity map failed: {message}")

    parts = run_tasks(client, evaluate_batch, tasks, failed, progress=progress)
    values = {name: np.concatenate([p[name] for p in parts]).reshape(samples, samples) for name in MEASURES}
    names, _ = map_joints(model)
    return {"model": model, "joints": names, "axis": axis, **values}


def write_map(result, out_dir=OUT_DIR):
    """``<out>/maps/<model>.png`` and ``.svg`` (the normalised ``det A`` and the reaction margin,
    the zero set of ``det A`` on both, the start posture marked) and ``.npz`` (the numbers)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model, axis = result["model"], np.degrees(result["axis"])
    folder = Path(out_dir) / "maps"
    folder.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    _, index = map_joints(model)
    start = np.degrees(model.q_rest[index])
    panels = (("hadamard", "det A / prod |rows of A| (sign: side of the singularity)", "RdBu"),
              ("margin", "reaction margin k / (|H_bm|_F |(H_bm P_Je)^+|_F)", "viridis"))
    for ax, (name, title, cmap) in zip(axes, panels):
        values = result[name]
        # the colour range from the values (the normalised det A is far below 1 on a long arm):
        # symmetric about 0 for the signed measure, from 0 for the margin
        hi = float(np.nanpercentile(np.abs(values), 99)) or 1.0
        lo = -hi if name == "hadamard" else 0.0
        mesh = ax.pcolormesh(axis, axis, values.T, cmap=cmap, vmin=lo, vmax=hi, shading="nearest",
                             rasterized=True)
        ax.contour(axis, axis, result["detA"].T, levels=[0.0], colors="k", linewidths=0.8)
        ax.plot(*start, "w*", ms=12, mec="k")
        ax.set(xlabel=f"{result['joints'][0]} (deg)", ylabel=f"{result['joints'][1]} (deg)", title=title)
        fig.colorbar(mesh, ax=ax)
    fig.suptitle(f"{model.name}: the dynamic singularity (black: det A = 0) over two joints, "
                 "the others at the start posture (star)")
    paths = [folder / f"{model.name}.png", folder / f"{model.name}.svg"]
    save_figure(fig, paths[0], dpi=110)
    save_figure(fig, paths[1])
    plt.close(fig)
    data = folder / f"{model.name}.npz"
    arrays = {"axis": result["axis"], "joints": np.array(result["joints"]), **{name: result[name] for name in MEASURES}}
    write_file(data, lambda f: np.savez(f, **arrays), mode="wb")
    return paths + [data]
