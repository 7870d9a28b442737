"""Reading the runtime's logs (``out/<model>/<scenario>.csv`` and ``.json``)."""

from __future__ import annotations

import json
import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import LogError
from .paths import OUT_DIR

@dataclass(frozen=True)
class Run:
    """One scenario's log: the columns of the CSV as arrays, and the JSON metrics."""

    ref: str
    columns: dict
    metrics: dict

    def __getitem__(self, name):
        return self.columns[name]

    @property
    def reference(self):
        """The reference of every step (rows x 24: ``p_d``, ``R_d`` column-major, ``V_d``,
        ``Vdot_d``), as the controller used it."""
        return self.stack("ref")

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

    The JSON says what the CSV must be (its name, its size in bytes, its CRC-32, its columns): a
    pair that does not match (a CSV from another run, one cut short) is refused rather than read.

    Raises
    ------
    FileNotFoundError
        The scenario has not been run (``fbm simulate <ref>``).
    LogError
        The CSV and the JSON do not belong together, or the CSV is unreadable.
    """
    base = Path(out_dir) / ref
    csv, meta = base.with_suffix(".csv"), base.with_suffix(".json")
    if not csv.is_file() or not meta.is_file():
        raise FileNotFoundError(f"no log for {ref} in {out_dir}: run `fbm simulate {ref}`")
    try:
        metrics = json.loads(meta.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise LogError(f"{meta} is not a run's JSON ({e}): run `fbm simulate {ref}` again") from e
    _check_pair(csv, metrics, ref)
    with open(csv) as f:
        names = f.readline().strip().split(",")
    if names != metrics["columns"]:
        raise LogError(f"{csv}: its columns are not the ones {meta.name} lists: run `fbm simulate {ref}` again")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # a log of the metrics only has no rows
            data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise LogError(f"{csv} is not a complete log ({e}): run `fbm simulate {ref}` again") from e
    if data.size == 0:
        data = np.empty((0, len(names)))
    if data.shape[1] != len(names):
        raise LogError(f"{csv} has {data.shape[1]} values per row for {len(names)} columns")
    columns = {name: data[:, i] for i, name in enumerate(names)}
    return Run(ref=ref, columns=columns, metrics=metrics)


def crc32_of(path):
    """The CRC-32 of a file's bytes (zlib's, as the SIL writes it into the JSON)."""
    crc = 0
    with open(path, "rb") as f:
        while block := f.read(1 << 20):
            crc = zlib.crc32(block, crc)
    return crc


def _check_pair(csv, metrics, ref):
    missing = [k for k in ("csv", "csv_bytes", "csv_crc32", "columns", "code_digest") if k not in metrics]
    if missing:
        raise LogError(f"{csv.with_suffix('.json')} lacks {missing[0]!r}: a log of an older runtime; "
                       f"run `fbm simulate {ref}` again")
    size = csv.stat().st_size
    if metrics["csv"] != csv.name or metrics["csv_bytes"] != size or metrics["csv_crc32"] != crc32_of(csv):
        raise LogError(f"{csv} ({size} bytes) is not the CSV its JSON describes ({metrics['csv']}, "
                       f"{metrics['csv_bytes']} bytes, CRC-32 {metrics['csv_crc32']}): run "
                       f"`fbm simulate {ref}` again")


def stale_reason(run, manifest):
    """Why a run's log was not written by the generated code of ``manifest``, or ``None``."""
    if run.metrics.get("code_digest") != manifest["code_digest"]:
        return (f"{run.ref} was logged by other generated code ({run.metrics.get('code_digest')}) than "
                f"generated/{manifest['model']}/ has now ({manifest['code_digest']}): run `fbm simulate "
                f"{run.ref}` again")
    return None
