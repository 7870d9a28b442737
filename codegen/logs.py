"""Reading the runtime's logs (``out/<model>/<scenario>.csv`` and ``.json``)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .paths import OUT_DIR

@dataclass(frozen=True)
class Run:
    """One scenario's log: the columns of the CSV as arrays, and the JSON metrics."""

    ref: str
    columns: dict
    metrics: dict

    def __getitem__(self, name):
        return self.columns[name]

    def stack(self, prefix):
        """Columns ``<prefix>_0, <prefix>_1, ...`` as an array (rows x n)."""
        names = sorted((c for c in self.columns if c.startswith(prefix + "_") and c[len(prefix) + 1:].isdigit()),
                       key=lambda c: int(c[len(prefix) + 1:]))
        return np.column_stack([self.columns[c] for c in names])

    @property
    def t(self):
        return self.columns["t"]

    def windows(self, mode=None):
        """(start, end) times of the stretches where ``mode`` != 0 (or == ``mode``)."""
        inside = self.columns["mode"] != 0 if mode is None else self.columns["mode"] == mode
        edges = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(int), [0]])))
        t = self.t
        return [(t[a], t[min(b, len(t) - 1)]) for a, b in zip(edges[::2], edges[1::2])]


def load_run(ref, out_dir=OUT_DIR):
    """Read the log and metrics of scenario ``<model>/<name>``.

    Raises
    ------
    FileNotFoundError
        The scenario has not been run (``fbm simulate <ref>``).
    """
    base = Path(out_dir) / ref
    csv, meta = base.with_suffix(".csv"), base.with_suffix(".json")
    if not csv.is_file() or not meta.is_file():
        raise FileNotFoundError(f"no log for {ref} in {out_dir}: run `fbm simulate {ref}`")
    with open(csv) as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    columns = {name: data[:, i] for i, name in enumerate(names)}
    return Run(ref=ref, columns=columns, metrics=json.loads(meta.read_text()))
