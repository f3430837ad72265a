"""Writing every sample of a sweep to NPZ (numpy) or Parquet (pyarrow), chunk by chunk.

Both writers stream: memory stays bounded by a chunk whatever the sweep size.
NPZ arrays (``np.load(path)``)::

    index (n,) int64, s0 (n, 6), dv (n, m) burn components, burn_dv (n, n_burns),
    total_dv (n,), ok (n,) bool, col_labels (m,) str, burn_names (n_burns,) str,
    seed () int64, length_unit () str

Parquet columns: ``index``, ``x … zdot``, one per component label (``NC.x``),
``|NC|`` per burn, ``total_dv``, ``ok``; seed and length unit in the schema
metadata.  Failed samples have NaN Δv and ``ok = False``.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from .._errors import RpoplanError, ScenarioError

__all__ = ["open_writer"]

_STATE = ("x", "y", "z", "xdot", "ydot", "zdot")


def open_writer(path, n: int, col_labels, burn_names, *, seed: int, length_unit: str):
    """A writer for ``path`` chosen by its suffix (``.npz`` or ``.parquet``)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".npz":
        return _NpzWriter(p, n, col_labels, burn_names, seed, length_unit)
    if suffix in (".parquet", ".pq"):
        try:
            import pyarrow
            import pyarrow.parquet  # noqa: F401
        except ImportError:
            raise RpoplanError(
                f"writing {p.name} needs pyarrow, which is not installed: pip install pyarrow"
                " (or save to a .npz file, which needs numpy only)"
            ) from None
        return _ParquetWriter(p, n, col_labels, burn_names, seed, length_unit)
    raise ScenarioError(
        f"unknown sample file type {p.suffix or '(none)'!r} for {str(p)!r}; use .npz or .parquet", field="save"
    )


class _NpzWriter:
    """Columns go to memory-mapped .npy files in a temporary folder; close() zips the written prefix."""

    def __init__(self, path: Path, n, col_labels, burn_names, seed, length_unit):
        self.path = path
        self.meta = {
            "col_labels": np.array(col_labels, dtype=str),
            "burn_names": np.array(burn_names, dtype=str),
            "seed": np.int64(seed),
            "length_unit": np.array(length_unit),
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = tempfile.mkdtemp(prefix=".rpoplan-sweep-", dir=path.parent)
        m, nb = len(col_labels), len(burn_names)
        shapes = {"index": ((n,), np.int64), "s0": ((n, 6), float), "dv": ((n, m), float),
                  "burn_dv": ((n, nb), float), "total_dv": ((n,), float), "ok": ((n,), bool)}
        self.arrays = {
            k: np.lib.format.open_memmap(os.path.join(self.tmp, k + ".npy"), mode="w+", dtype=dt, shape=shp)
            for k, (shp, dt) in shapes.items()
        }
        self.done = 0

    def write(self, lo, hi, X, comps, mags, ok) -> None:
        a = self.arrays
        a["index"][lo:hi] = np.arange(lo, hi)
        a["s0"][lo:hi] = X
        a["dv"][lo:hi] = comps
        a["burn_dv"][lo:hi] = mags[:-1].T
        a["total_dv"][lo:hi] = mags[-1]
        a["ok"][lo:hi] = ok
        self.done = max(self.done, hi)

    def close(self, done: int) -> None:
        try:
            with zipfile.ZipFile(self.path, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
                for k, arr in self.arrays.items():
                    with zf.open(k + ".npy", "w", force_zip64=True) as fh:
                        np.lib.format.write_array(fh, np.asarray(arr[:done]), allow_pickle=False)
                for k, v in self.meta.items():
                    with zf.open(k + ".npy", "w") as fh:
                        np.lib.format.write_array(fh, np.asarray(v), allow_pickle=False)
        finally:
            self.arrays.clear()
            shutil.rmtree(self.tmp, ignore_errors=True)

    def abort(self) -> None:
        self.arrays.clear()
        shutil.rmtree(self.tmp, ignore_errors=True)


class _ParquetWriter:
    def __init__(self, path: Path, n, col_labels, burn_names, seed, length_unit):
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.pa = pa
        self.cols = ["index", *_STATE, *col_labels, *[f"|{b}|" for b in burn_names], "total_dv", "ok"]
        fields = [pa.field("index", pa.int64())] + [pa.field(c, pa.float64()) for c in self.cols[1:-1]]
        fields.append(pa.field("ok", pa.bool_()))
        schema = pa.schema(fields, metadata={"seed": str(seed), "length_unit": length_unit})
        path.parent.mkdir(parents=True, exist_ok=True)
        self.writer = pq.ParquetWriter(str(path), schema)
        self.schema = schema

    def write(self, lo, hi, X, comps, mags, ok) -> None:
        pa = self.pa
        data = [np.arange(lo, hi, dtype=np.int64)] + list(X.T) + list(comps.T) + list(mags) + [np.asarray(ok)]
        self.writer.write_table(pa.Table.from_arrays([pa.array(np.ascontiguousarray(d)) for d in data],
                                                     schema=self.schema))

    def close(self, done: int) -> None:
        self.writer.close()

    def abort(self) -> None:
        self.writer.close()
