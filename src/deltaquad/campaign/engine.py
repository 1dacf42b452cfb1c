"""Run a campaign on Dask: a ``LocalCluster`` (one single-threaded worker process per
core asked for) by default, the scheduler at ``tcp://host:port`` when given.

Only the runs without a row on disk are submitted (resumable: a finished run is never
re-run, a killed campaign restarts where it was, a changed spec runs only the runs whose
resolved scenario changed). They go out longest first (:func:`longest_first`) with
``client.map`` as tasks of one to four runs (:func:`runs_per_task`), keeping a window of
about four tasks per worker thread in flight, refilled from ``as_completed``, so tens of
thousands of runs never flood the scheduler; each run's row is written by the client as
its task returns. A task that errors (a worker that died under it, say) is split into
its runs, each sent again alone; a single run that errors is recorded as a failed row
with the error text.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa

from .progress import Progress
from .spec import CampaignSpec
from .store import Store
from .worker import code_version, failed_row, job, pack, run_batch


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
    cluster = local_cluster(workers)
    try:
        return Client(cluster), cluster
    except BaseException:
        close_cluster(cluster)
        raise


# The local cluster's Dask settings. A run is single-threaded C++ that releases the GIL,
# so every CPU-second a worker process, its nanny or the scheduler spends on itself is
# taken from the runs on a 2-core machine (docs/campaigns.md, "Speed", has the figures):
# - the statistical profiler samples every thread's stack every 10 ms: off;
# - the event-loop health tick runs every 20 ms in each of the scheduler, the nannies
#   and the workers: every 1 s (a loop blocked for `tick.limit`, 3 s, is still reported);
# - the system monitor (the dashboard's CPU and memory plots) samples psutil every
#   500 ms, host-wide disk counters included: every 5 s, no disk counters, and no GIL
#   contention poll (1 ms when `gilknocker` is installed);
# - the memory monitors poll psutil every 100 ms: every 1 s; a worker holds no data
#   (each row goes back to the client at once), so spilling and pausing are off; the
#   nanny still restarts a worker past 95 % of its memory limit;
# - the nanny sets MALLOC_TRIM_THRESHOLD_ = 65536 in the workers, which makes glibc
#   return freed memory at once and disables its adaptive mmap threshold, so a run's
#   large arrays are page-faulted in afresh every time (6-15x the page faults of a plain
#   process): unset, so a worker allocates like the serial loop. The BLAS/OpenMP
#   thread counts stay pinned to 1 (the nanny's own default).
CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.disk": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.worker.memory.target": False,
    "distributed.worker.memory.spill": False,
    "distributed.worker.memory.pause": False,
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}


def local_cluster(workers: int, config: dict | None = None):
    """A LocalCluster of ``workers`` single-threaded worker processes with the settings of
    :data:`CLUSTER_CONFIG` (``config``: others instead, e.g. ``{}`` for Dask's defaults),
    the dashboard (and the HTTP health routes) on a free port (8787 may belong to another
    cluster). Close it with :func:`close_cluster`, which gives this process its environment
    back (below)."""
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set(CLUSTER_CONFIG if config is None else config):
        # each nanny writes its pre-spawn environment (OMP_NUM_THREADS=1, ...; Dask's defaults
        # also MALLOC_TRIM_THRESHOLD_) and PYTHONHASHSEED, __DASK_PARENT_PID into this
        # process's os.environ before it spawns a worker, at the start and at every restart;
        # the whole environment before the cluster, to put back
        saved = dict(os.environ)
        try:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                                   silence_logs=logging.ERROR)
        except BaseException:
            _restore_environ(saved)
            raise
    cluster._deltaquad_environ = saved
    return cluster


def _restore_environ(saved: dict[str, str]) -> None:
    """os.environ back to ``saved``: the variables added since unset, the changed ones reset."""
    for k in [k for k in os.environ if k not in saved]:
        del os.environ[k]
    for k, v in saved.items():
        if os.environ.get(k) != v:
            os.environ[k] = v


def _quiet_logs() -> None:
    logging.getLogger("distributed").setLevel(logging.CRITICAL)


def close_cluster(client, cluster=None) -> None:
    """Close a client (and its own cluster). The workers' Dask logs are turned down to
    CRITICAL first: while a LocalCluster shuts down, a worker's heartbeat can race the
    scheduler's exit and log a harmless ERROR with a traceback; errors of runs are rows.
    A cluster of :func:`local_cluster`: the variables its nannies set in this process's
    environment get their values from before the cluster back (unset where they were), so
    what runs here afterwards (a serial loop, a process pool it starts) sees the environment
    it had."""
    try:
        if cluster is not None:
            try:
                client.run(_quiet_logs)
            except Exception:  # noqa: BLE001 - a worker already gone has nothing left to log
                pass
        client.close()
        if cluster is not None:
            cluster.close()
    finally:
        saved = getattr(cluster, "_deltaquad_environ", None)
        if saved is not None:
            _restore_environ(saved)


# At most this many runs in one task: a task's cost to Dask (8-11 ms of CPU time over the
# client, the scheduler and the worker on the engine's path on a loaded 2-core machine,
# 2 % of a 21 s flight; 3.3-3.7 ms a run in tasks of four) is shared by its runs, while a
# killed campaign repeats at most the runs of the tasks in flight.
MAX_RUNS_PER_TASK = 4


def runs_per_task(remaining: int, nthreads: int, cap: int = MAX_RUNS_PER_TASK) -> int:
    """Runs in the next task (guided scheduling): half of each thread's share of the runs
    not yet submitted, between 1 and ``cap``. A large campaign goes out in tasks of
    ``cap`` runs; once fewer than ``4 * nthreads`` runs are left they go out one per task,
    so the workers finish together. With each worker holding its running task and one
    queued, finishing times that vary by 5-15 % leave the workers as idle at the end as
    with single runs throughout (a simulation of 20-300 runs on 2 workers), while a
    campaign of 30 runs on 2 workers needs 14 tasks instead of 30."""
    return max(1, min(cap, remaining // (2 * max(1, nthreads))))


def longest_first(jobs: list[dict]) -> list[dict]:
    """``jobs`` in the order they go out: the most physics steps first (a job's ``ticks``),
    equal ones in the given order. The short runs go last, so they even out the workers'
    ends: a worker that finishes early takes a short run instead of idling while the other
    flies a long one."""
    return sorted(jobs, key=lambda j: -j.get("ticks", 0))


def execute(jobs: list[dict], store, *, scheduler: str | None = None, workers: int = 2,
            progress: Progress | None = None, window_per_thread: int = 4, client=None) -> int:
    """Run ``jobs`` on Dask, writing each row (``store.write``) as it arrives; the number of
    failed rows. The runs go out longest first (a job's ``ticks``, its physics steps; equal
    ones in the given order), so the last tasks are the shortest and the workers finish
    close together. Tasks of :func:`runs_per_task` runs (at most
    :data:`MAX_RUNS_PER_TASK`); a window of about ``window_per_thread`` tasks per
    worker thread in flight. ``client``: a Dask client to use (and leave open) instead of
    one made from ``scheduler``/``workers``."""
    from dask.distributed import as_completed

    own = client is None
    cluster = None
    if own:
        client, cluster = _client(scheduler, workers)
    failed = 0
    try:
        nthreads = max(1, sum(client.nthreads().values()))
        window = max(2, window_per_thread * nthreads)
        pending = longest_first(jobs)[::-1]  # popped from the end
        by_key: dict[str, list[dict]] = {}

        def submit(n: int) -> list:
            batches = []
            while pending and len(batches) < n:
                k = runs_per_task(len(pending), nthreads)
                batches.append([pending.pop() for _ in range(min(k, len(pending)))])
            return _map(batches)

        def _map(batches: list[list[dict]]) -> list:
            if not batches:
                return []
            keys = [f"deltaquad-run-{b[0]['run_id']}" + (f"+{len(b) - 1}" if len(b) > 1 else "") for b in batches]
            by_key.update(zip(keys, batches))
            return client.map(run_batch, [pack(b) for b in batches], key=keys, retries=0)

        if progress is not None:
            progress.start()
        first = submit(window)
        ac = as_completed(first)
        in_flight = len(first)
        for fut in ac:
            batch = by_key.pop(fut.key)
            in_flight -= 1
            try:
                rows = fut.result()
            except Exception as e:  # noqa: BLE001 - the worker died or Dask gave up on the task
                if len(batch) > 1:  # which run killed it is unknown: each run again, alone
                    fut.release()
                    again = _map([[j] for j in batch])
                    in_flight += len(again)
                    ac.update(again)
                    continue
                rows = [failed_row(batch[0], f"{type(e).__name__}: {e}")]
            fut.release()
            for row in rows:
                store.write(row)
                failed += row["status"] != "ok"
                if progress is not None:
                    progress.update(row["status"] != "ok")
            if in_flight <= window // 2:
                more = submit(window - in_flight)
                in_flight += len(more)
                ac.update(more)
    finally:
        if own:
            close_cluster(client, cluster)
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
