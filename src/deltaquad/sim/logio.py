"""Columnar run logs in Parquet, written incrementally.

Each stream (truth, motors, battery, ...) is a Parquet dataset: a directory
``log/<stream>/`` of parts ``part-NNNNN.parquet``, one per chunk of simulated time,
each written under a temporary name and renamed when complete. A run that crashes or is
killed leaves every finished part readable; a finished run is the same layout (no
rewrite at the end). Any Parquet reader opens a stream directory as one table
(``pyarrow.parquet.read_table("out/log/truth")``, ``pandas.read_parquet``); parts sort
by name in time order. :func:`read_stream` does that here.

Cost (benchmarks/sim.py): Parquet's dictionary encoding is most of the writing time
(float columns rarely repeat), so it is off; so are the column statistics (min/max per
column chunk, for readers that skip row groups: nothing here reads a part partially), which
cost 40 % of a part's writing time (1.8 -> 1.05 ms for a 1000 x 17 part); snappy
compression stays. The parts are written by a background thread
(``background=True``, as the runner writes) while the C++ loop runs the next chunk (both release
the GIL); at most ``queue_parts`` chunks wait, so memory stays bounded, and a killed
run keeps every part already renamed into place.
"""

from __future__ import annotations

import json
import os
import queue
import threading
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

COMPRESSION = "snappy"  # cheap enough for the loop's chunk rate; zstd costs ~50 % more time
USE_DICTIONARY = False  # dictionary encoding of float columns costs ~70 % of the writing time
WRITE_STATISTICS = False  # min/max per column chunk: 40 % of a part's writing time, read by nothing here


def _write_part(path: Path, columns: list[str], rows: np.ndarray) -> None:
    cols = np.ascontiguousarray(rows.T)  # one transpose; each column then converts without a copy
    table = pa.table({c: cols[i] for i, c in enumerate(columns)})
    tmp = path.with_name("." + path.name + ".tmp")
    pq.write_table(table, tmp, compression=COMPRESSION, use_dictionary=USE_DICTIONARY,
                   write_statistics=WRITE_STATISTICS)
    os.replace(tmp, path)  # a part appears whole or not at all


class LogWriter:
    def __init__(self, root: str | Path, metadata: dict | None = None, *, background: bool = False,
                 queue_parts: int = 24):
        self.root = Path(root) / "log"
        self.root.mkdir(parents=True, exist_ok=True)
        self.parts: dict[str, int] = {}
        self.rows: dict[str, int] = {}
        self.columns: dict[str, list[str]] = {}
        self._error: BaseException | None = None
        self._queue: queue.Queue | None = None
        self._thread: threading.Thread | None = None
        if background:
            self._queue = queue.Queue(maxsize=max(1, queue_parts))
            self._thread = threading.Thread(target=self._drain, name="deltaquad-log", daemon=True)
            self._thread.start()
        if metadata is not None:  # written whole or not at all, like the parts
            tmp = self.root / ".meta.json.tmp"
            tmp.write_text(json.dumps(metadata, indent=1, default=str))
            os.replace(tmp, self.root / "meta.json")

    def _drain(self) -> None:
        while True:
            job = self._queue.get()
            if job is None:
                return
            if self._error is None:
                try:
                    _write_part(*job)
                except BaseException as e:  # noqa: BLE001  re-raised in the caller's thread
                    self._error = e

    def _check(self) -> None:
        if self._error is not None:
            e, self._error = self._error, None
            raise e

    def append(self, stream: str, columns: list[str], rows: np.ndarray) -> None:
        """Queue (or write) ``rows`` as the stream's next part; ``rows`` must not change afterwards."""
        self._check()
        if stream not in self.columns:
            self.columns[stream] = list(columns)
            (self.root / stream).mkdir(exist_ok=True)
        self.rows[stream] = self.rows.get(stream, 0) + len(rows)
        if len(rows) == 0:
            return
        k = self.parts.get(stream, 0)
        job = (self.root / stream / f"part-{k:05d}.parquet", self.columns[stream], rows)
        if self._queue is not None:
            self._queue.put(job)
        else:
            _write_part(*job)
        self.parts[stream] = k + 1

    def flush(self) -> None:
        """Wait until every queued part is on disk."""
        if self._thread is not None:
            self._queue.put(None)
            self._thread.join()
            self._thread = None
            self._queue = None
        self._check()

    def close(self) -> None:
        """Write what is queued; streams that got no rows get an empty part, so every stream
        reads as a table."""
        self.flush()
        for stream, cols in self.columns.items():
            if self.parts.get(stream, 0) == 0:
                pq.write_table(pa.table({c: pa.array([], pa.float64()) for c in cols}),
                               self.root / stream / "part-00000.parquet")


def stream_path(run_dir: str | Path, stream: str) -> Path:
    return Path(run_dir) / "log" / stream


def read_stream(run_dir: str | Path, stream: str) -> pa.Table:
    """One stream of a run (finished, or cut short by a crash), in time order."""
    parts = sorted(stream_path(run_dir, stream).glob("part-*.parquet"))  # temporary .part-*.tmp never match
    if not parts:
        raise FileNotFoundError(f"no log for stream {stream!r} under {Path(run_dir) / 'log'}")
    tables = []
    for p in parts:
        try:
            tables.append(pq.read_table(p))
        except pa.ArrowException as e:  # a part damaged after it was written (the writer renames only whole parts)
            raise ValueError(f"log part {str(p)!r} cannot be read: {e}") from None
    try:
        return pa.concat_tables(tables)
    except pa.ArrowException as e:
        raise ValueError(f"the parts of stream {stream!r} under {str(Path(run_dir) / 'log')!r} do not match: {e}") from None


def read_stream_numpy(run_dir: str | Path, stream: str) -> dict[str, np.ndarray]:
    t = read_stream(run_dir, stream)
    return {c: t.column(c).to_numpy() for c in t.column_names}
