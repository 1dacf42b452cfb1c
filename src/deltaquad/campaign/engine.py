"""Run a campaign on Dask: a ``LocalCluster`` (one single-threaded worker process per
core asked for) by default, the scheduler at ``tcp://host:port`` when given.

Only the runs without a row on disk are submitted (resumable: a finished run is never
re-run, a killed campaign restarts where it was, a changed spec runs only the runs whose
resolved scenario changed). They go out with ``client.map`` in batches that keep a
window of about four runs per worker thread in flight, refilled from ``as_completed``,
so tens of thousands of runs never flood the scheduler; each finished run's row is
written by the client as it arrives. A future that errors (a worker that died under a
run, say) is recorded as a failed row with the error text.
"""

from __future__ import annotations

import itertools
import logging
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa

from .progress import Progress
from .spec import CampaignSpec
from .store import Store
from .worker import code_version, failed_row, job, run_one


@dataclass
class CampaignResult:
    total: int          # runs in the spec
    skipped: int        # already on disk at the start
    ran: int            # run now
    failed: int         # failed rows among all the spec's runs
    wall_time_s: float
    table: pa.Table
    results: Path
    report: Path | None


def _client(scheduler: str | None, workers: int):
    from dask.distributed import Client

    if scheduler:
        return Client(scheduler, timeout="30s"), None
    return Client(cluster := local_cluster(workers)), cluster


def local_cluster(workers: int):
    """A LocalCluster of ``workers`` single-threaded worker processes: the dashboard (and
    the HTTP health routes) on a free port (8787 may belong to another cluster), the
    workers' statistical profiler off (it samples every 10 ms; a run is C++ anyway)."""
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set({"distributed.worker.profile.enabled": False}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                            silence_logs=logging.ERROR)


def execute(jobs: list[dict], store: Store, *, scheduler: str | None = None, workers: int = 2,
            progress: Progress | None = None, window_per_thread: int = 4) -> int:
    """Run ``jobs`` on Dask, writing each row as it arrives; the number of failed rows."""
    from dask.distributed import as_completed

    client, cluster = _client(scheduler, workers)
    failed = 0
    try:
        nthreads = max(1, sum(client.nthreads().values()))
        window = max(2, window_per_thread * nthreads)
        pending = iter(jobs)
        by_key: dict[str, dict] = {}

        def submit(n: int) -> list:
            batch = list(itertools.islice(pending, n))
            if not batch:
                return []
            keys = [f"deltaquad-run-{j['run_id']}" for j in batch]
            by_key.update(zip(keys, batch))
            return client.map(run_one, batch, key=keys, retries=0)

        if progress is not None:
            progress.start()
        ac = as_completed(submit(window))
        in_flight = min(window, len(jobs))
        for fut in ac:
            j = by_key.pop(fut.key)
            try:
                row = fut.result()
            except Exception as e:  # noqa: BLE001 - the worker died or Dask gave up on the task
                row = failed_row(j, f"{type(e).__name__}: {e}")
            fut.release()
            store.write(row)
            in_flight -= 1
            failed += row["status"] != "ok"
            if progress is not None:
                progress.update(row["status"] != "ok")
            if in_flight <= window // 2:
                more = submit(window - in_flight)
                in_flight += len(more)
                ac.update(more)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return failed


def run_campaign(spec: CampaignSpec, out: str | Path, *, scheduler: str | None = None, workers: int = 2,
                 progress: bool | None = None, report: bool = True, stream=None) -> CampaignResult:
    """Run every run of ``spec`` that has no row in ``out`` yet; write ``out``/results.parquet
    (the spec's runs, with ``success``) and the report. ``progress``: None = a bar when
    ``stream`` (stderr) is a terminal, plain lines otherwise; False = silent."""
    t0 = time.perf_counter()
    stream = stream if stream is not None else sys.stderr
    code = code_version()
    runs = spec.runs(code)
    store = Store(out)
    store.remove_stray_temporaries()
    (store.out / "spec.toml").write_text(spec.path.read_text())
    done = store.done()
    todo = [r for r in runs if r.run_id not in done]
    skipped = len(runs) - len(todo)
    bar = None
    if progress is not False:
        failed0 = _count_failed(store, [r.run_id for r in runs if r.run_id in done])
        bar = Progress(len(runs), skipped, failed0, stream=stream, tty=None if progress is None else True)
        bar.note(f"campaign {spec.name}: {len(runs)} runs, {skipped} already done, {len(todo)} to run "
                 f"({'scheduler ' + scheduler if scheduler else f'{workers} local workers'})")
    if todo:
        execute([job(r, spec.name, code) for r in todo], store, scheduler=scheduler, workers=workers, progress=bar)
    if bar is not None:
        bar.close()
    table = with_success(store.read([r.run_id for r in runs]), spec.success)
    path = store.write_results(table)
    rep = None
    if report:
        from .report import write_report

        rep = write_report(table, spec, store.out)
    failed = sum(1 for s in table.column("status").to_pylist() if s != "ok")
    return CampaignResult(len(runs), skipped, len(todo), failed, time.perf_counter() - t0, table, path, rep)


def _count_failed(store: Store, run_ids: list[str]) -> int:
    if not run_ids:
        return 0
    return sum(1 for s in store.read(run_ids).column("status").to_pylist() if s != "ok")


def with_success(table: pa.Table, bounds: dict) -> pa.Table:
    """``success``: the run flew (status ok), its flight completed, and every bound of the
    spec's ``[success]`` (metric <= bound) holds."""
    n = table.num_rows
    cols = set(table.column_names)
    status = table.column("status").to_pylist()
    term = table.column("termination").to_pylist() if "termination" in cols else [None] * n
    ok = [s == "ok" and t == "completed" for s, t in zip(status, term)]
    for metric, bound in bounds.items():
        vals = table.column(metric).to_pylist() if metric in cols else [None] * n
        ok = [o and v is not None and math.isfinite(v) and v <= bound for o, v in zip(ok, vals)]
    if "success" in cols:
        table = table.drop_columns(["success"])
    return table.append_column("success", pa.array(ok, pa.bool_()))
