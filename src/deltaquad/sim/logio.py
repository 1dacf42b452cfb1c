"""Columnar run logs in Parquet, written incrementally.

During a run each stream (truth, motors, battery, ...) is a directory of parts
``log/<stream>/part-NNNNN.parquet``, one per chunk, each written to a temporary name
and renamed when complete: a run that crashes leaves every finished part readable.
``LogWriter.close()`` compacts a finished run into ``log/<stream>.parquet``.
:func:`read_stream` reads either form.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq


class LogWriter:
    def __init__(self, root: str | Path, metadata: dict | None = None):
        self.root = Path(root) / "log"
        self.root.mkdir(parents=True, exist_ok=True)
        self.parts: dict[str, int] = {}
        self.rows: dict[str, int] = {}
        self.columns: dict[str, list[str]] = {}
        if metadata is not None:
            (self.root / "meta.json").write_text(json.dumps(metadata, indent=1, default=str))

    def append(self, stream: str, columns: list[str], rows: np.ndarray) -> None:
        self.columns.setdefault(stream, list(columns))
        self.rows[stream] = self.rows.get(stream, 0) + len(rows)
        if len(rows) == 0:
            return
        d = self.root / stream
        d.mkdir(exist_ok=True)
        k = self.parts.get(stream, 0)
        table = pa.table({c: rows[:, i] for i, c in enumerate(columns)})
        tmp = d / f".part-{k:05d}.parquet.tmp"
        pq.write_table(table, tmp, compression="zstd")
        os.replace(tmp, d / f"part-{k:05d}.parquet")
        self.parts[stream] = k + 1

    def close(self, compact: bool = True) -> None:
        if not compact:
            return
        for stream in list(self.columns):
            d = self.root / stream
            if not d.is_dir():
                cols = self.columns[stream]
                pq.write_table(pa.table({c: pa.array([], pa.float64()) for c in cols}), self.root / f"{stream}.parquet")
                continue
            parts = sorted(d.glob("part-*.parquet"))
            with pq.ParquetWriter(self.root / f".{stream}.parquet.tmp", pq.read_schema(parts[0]),
                                  compression="zstd") as w:
                for p in parts:
                    w.write_table(pq.read_table(p))
            os.replace(self.root / f".{stream}.parquet.tmp", self.root / f"{stream}.parquet")
            shutil.rmtree(d)


def read_stream(run_dir: str | Path, stream: str) -> pa.Table:
    """One stream of a run (compacted or still in parts, e.g. after a crash)."""
    root = Path(run_dir) / "log"
    f = root / f"{stream}.parquet"
    if f.exists():
        return pq.read_table(f)
    parts = sorted((root / stream).glob("part-*.parquet"))
    if not parts:
        raise FileNotFoundError(f"no log for stream {stream!r} under {root}")
    return pa.concat_tables(pq.read_table(p) for p in parts)


def read_stream_numpy(run_dir: str | Path, stream: str) -> dict[str, np.ndarray]:
    t = read_stream(run_dir, stream)
    return {c: t.column(c).to_numpy() for c in t.column_names}
