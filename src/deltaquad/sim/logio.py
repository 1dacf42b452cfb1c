"""Columnar run logs in Parquet, written incrementally.

Each stream (truth, motors, battery, ...) is a Parquet dataset: a directory
``log/<stream>/`` of parts ``part-NNNNN.parquet``, each written under a temporary name
and renamed when complete. A run that crashes or is killed leaves every finished part
readable; a finished run is the same layout (no rewrite at the end). Any Parquet reader
opens a stream directory as one table (``pyarrow.parquet.read_table("out/log/truth")``,
``pandas.read_parquet``); parts sort by name in time order. :func:`read_stream` does
that here.

Rows come in with :meth:`LogWriter.append` (the runner appends every chunk of the loop)
and stay in memory until :meth:`LogWriter.cut`, which makes the rows of each stream
since the last cut one part; the caller decides when (the runner: every
``logging.part_s`` of simulated time, sooner when ``logging.part_wall_s`` of wall time
has passed, and at the end). A part has a fixed cost (about 0.7 ms of CPU whatever its
size, pyarrow's) on top of its rows' (benchmarks/sim.py), so fewer, larger parts cost
less; a kill loses the rows since the last cut and the parts still queued.

Cost: Parquet's dictionary encoding is most of the writing time (float columns rarely
repeat), so it is off; so are the column statistics (min/max per column chunk, for
readers that skip row groups: nothing here reads a part partially), which cost 40 % of
a part's writing time (1.8 -> 1.05 ms for a 1000 x 17 part); snappy compression stays.
The parts are written by a background thread (``background=True``, as the runner writes)
while the C++ loop runs on with the GIL released; the writer holds the GIL for much of a
part (pyarrow's Python around the Parquet writer), and a loop that ends its chunk then
waits for it: another reason for few parts. Memory is bounded by the caller's part
length: the rows since the last cut (the runner's ``logging.part_s`` of simulated time,
at most 60 s, scenario.Logging) and at most ``queue_parts`` parts waiting. A killed run
keeps every part already renamed into place; the rows since the last cut and the parts
still queued are lost. The last cut's parts (:meth:`LogWriter.close`) are written where
every other part is, by the background thread behind the parts still queued, in stream
order (in-line by the caller without ``background``); :meth:`close` returns once they are
on disk.

A failed write stops the whole log: once any part of any stream fails, no part of any
stream is started after it (the queued ones are dropped, :meth:`close` writes nothing
more), so no stream has a gap (a part k + 1 without its part k) and the streams end within
a part of each other. The failure is sticky: :meth:`append`, :meth:`cut`, :meth:`flush`
and :meth:`close` raise it from then on (the first error, as raised by the write).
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


def _write_part(path: Path, columns: list[str], chunks: list[np.ndarray]) -> None:
    # one copy into column order (the chunks joined); each column then converts without a copy;
    # no chunks: an empty part (every column float64, no rows)
    cols = np.concatenate([c.T for c in chunks], axis=1) if chunks else np.zeros((len(columns), 0))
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
        self._pending: dict[str, list[np.ndarray]] = {}  # stream -> rows appended since the last cut
        self._failed: BaseException | None = None  # the first failed write; never cleared
        self._closed = False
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
            try:
                if job is None:
                    return
                if self._failed is None:  # after a failure nothing more is written
                    self._write(job)
            finally:
                self._queue.task_done()

    def _write(self, job: tuple) -> bool:
        """Write one part unless a part has failed already; a failure is recorded (sticky)."""
        if self._failed is not None:
            return False
        try:
            _write_part(*job)
        except BaseException as e:  # noqa: BLE001  re-raised in the caller's thread (_check)
            if self._failed is None:
                self._failed = e
            return False
        return True

    @property
    def failed(self) -> BaseException | None:
        """The first failed write (None: none failed)."""
        return self._failed

    @property
    def closed(self) -> bool:
        return self._closed

    def _check(self) -> None:
        if self._failed is not None:
            raise self._failed

    def append(self, stream: str, columns: list[str], rows: np.ndarray) -> None:
        """Add ``rows`` to the stream's next part (written at the next :meth:`cut`);
        ``rows`` must not change afterwards."""
        self._check()
        if stream not in self.columns:
            self.columns[stream] = list(columns)
            (self.root / stream).mkdir(exist_ok=True)
        self.rows[stream] = self.rows.get(stream, 0) + len(rows)
        if len(rows):
            self._pending.setdefault(stream, []).append(rows)

    def pending_rows(self, stream: str) -> int:
        """Rows of ``stream`` appended since the last cut (not on disk yet)."""
        return sum(len(c) for c in self._pending.get(stream, ()))

    def _jobs(self, last: bool = False) -> list[tuple]:
        """One part per stream with rows since the last cut (numbered), the pending rows cleared;
        ``last``: also an empty part for every stream that has none yet (it still reads as a
        table; ``parts`` counts the parts with rows)."""
        jobs = []
        for stream in self.columns:
            chunks = self._pending.get(stream)
            k = self.parts.get(stream, 0)
            if chunks:
                self.parts[stream] = k + 1
            elif not (last and k == 0):
                continue
            jobs.append((self.root / stream / f"part-{k:05d}.parquet", self.columns[stream], chunks or []))
        self._pending = {}
        return jobs

    def cut(self) -> None:
        """End the current part of every stream: the rows appended since the last cut become
        each stream's next part, queued (or written)."""
        self._check()
        for job in self._jobs():
            if self._queue is not None:
                self._queue.put(job)
            elif not self._write(job):
                self._check()

    def flush(self) -> None:
        """Wait until every queued part is on disk (rows not cut yet stay pending)."""
        if self._thread is not None:
            self._queue.put(None)
            self._thread.join()
            self._thread = None
            self._queue = None
        self._check()

    def close(self) -> None:
        """Cut and write everything; streams that got no rows get an empty part, so every
        stream reads as a table. Once only: a second call does nothing (the runner closes on
        every exit). A failed part (now or earlier) is raised, and nothing is written after it."""
        if self._closed:
            self._check()
            return
        self._closed = True
        try:
            self._check()
            for job in self._jobs(last=True):
                # one writer, in order: the background thread takes the last parts behind every
                # earlier one (a stream's parts are renamed in order, so a kill never leaves a
                # gap; after a failed part it writes nothing more); in-line, the caller does
                if self._queue is not None:
                    self._queue.put(job)
                elif not self._write(job):
                    break
        finally:
            self.flush()  # waits for the writer; raises the first failure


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
