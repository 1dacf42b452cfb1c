"""Columnar run logs in Parquet, written incrementally.

Each stream (truth, motors, battery, ...) is a Parquet dataset: a directory
``log/<stream>/`` of parts ``part-NNNNN.parquet``, one per chunk of simulated time,
each written under a temporary name and renamed when complete. A run that crashes or is
killed leaves every finished part readable; a finished run is the same layout (no
rewrite at the end). Any Parquet reader opens a stream directory as one table
(``pyarrow.parquet.read_table("out/log/truth")``, ``pandas.read_parquet``); parts sort
by name in time order. :func:`read_stream` does that here.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

COMPRESSION = "snappy"  # cheap enough for the loop's chunk rate; zstd costs ~50 % more time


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
        if stream not in self.columns:
            self.columns[stream] = list(columns)
            (self.root / stream).mkdir(exist_ok=True)
        self.rows[stream] = self.rows.get(stream, 0) + len(rows)
        if len(rows) == 0:
            return
        k = self.parts.get(stream, 0)
        cols = np.ascontiguousarray(rows.T)  # one transpose; each column then converts without a copy
        table = pa.table({c: cols[i] for i, c in enumerate(columns)})
        d = self.root / stream
        tmp = d / f".part-{k:05d}.parquet.tmp"
        pq.write_table(table, tmp, compression=COMPRESSION)
        os.replace(tmp, d / f"part-{k:05d}.parquet")
        self.parts[stream] = k + 1

    def close(self) -> None:
        """Streams that got no rows get an empty part, so every stream reads as a table."""
        for stream, cols in self.columns.items():
            if self.parts.get(stream, 0) == 0:
                pq.write_table(pa.table({c: pa.array([], pa.float64()) for c in cols}),
                               self.root / stream / "part-00000.parquet")


def stream_path(run_dir: str | Path, stream: str) -> Path:
    return Path(run_dir) / "log" / stream


def read_stream(run_dir: str | Path, stream: str) -> pa.Table:
    """One stream of a run (finished, or cut short by a crash), in time order."""
    parts = sorted(stream_path(run_dir, stream).glob("part-*.parquet"))
    if not parts:
        raise FileNotFoundError(f"no log for stream {stream!r} under {Path(run_dir) / 'log'}")
    return pa.concat_tables(pq.read_table(p) for p in parts)


def read_stream_numpy(run_dir: str | Path, stream: str) -> dict[str, np.ndarray]:
    t = read_stream(run_dir, stream)
    return {c: t.column(c).to_numpy() for c in t.column_names}
