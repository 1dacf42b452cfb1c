"""Campaign benchmark: runs per minute on a Dask LocalCluster of N single-threaded worker
processes against a plain serial loop over the same runs in this process, as a ratio
(goal >= 1.8x with 2 workers on 2 cores), and against N plain processes
(``multiprocessing``, no Dask: the machine's own ceiling; on a virtual machine two vCPUs
need not give twice the work of one).

The runs are a campaign's: by default 40 runs spread evenly over the shipped
``campaigns/payload-robustness.toml`` (21 s flights: the thesis arm move after a 15 s
hover, three controllers, payloads, wind, turbulence and sensor noise). Each run is the
campaign worker's own function (``deltaquad.campaign.worker.run_one``: rebuild the
scenario, build the model, fly, make the row) in all three modes, so every mode does the
same work; the Dask mode goes through the campaign engine (``engine.execute``: its
cluster settings, its tasks of one to four runs, its window of tasks in flight); nothing
is written to disk, so the figure is the engine's, not the disk's.

The modes take turns in ``--rounds`` rounds (each round: its share of the runs serially,
over the plain processes, on a fresh cluster), so a drift of the machine's speed (a
virtual machine's host; other users) falls on all three alike. The cluster start-up is
timed apart. Every mode also accounts its CPU time per run, which the machine's load
affects much less than the wall time (printed over the plain processes' as Dask's overhead): the run itself (its thread), the rest of the worker
processes (Dask's own threads), and this process (the client, the scheduler and the
nannies of the local cluster). The load average before and after is printed, and Linux's
autogroup scheduling when on: the CPU is shared fairly between sessions first, so on a
loaded machine the workers, which are in the campaign's session, split that session's
share instead of adding a core each.

    .venv/bin/python benchmarks/campaign.py [--runs 40] [--rounds 2] [--duration S] [--workers 2]
        [--spec campaigns/payload-robustness.toml] [--single-run-tasks] [--dask-defaults] [--machinery S]
        [--json out.json]

``--machinery S`` measures only Dask's own CPU time: an idle cluster for S seconds with
Dask's default settings, with each group of the engine's settings alone and with all of
them, and 400 runs' worth of empty tasks carrying real jobs, in tasks of 1 and of 4 runs.
``--single-run-tasks`` adds the campaign's cluster with one run per task (what the tasks
of several runs save; the default 20 runs a round go out one per task anyway), ``--dask-defaults`` a cluster with Dask's default settings, one
run per task (what the engine's settings save).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import statistics
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import psutil  # noqa: E402 - a dependency of dask.distributed

from deltaquad.campaign import engine  # noqa: E402
from deltaquad.campaign.spec import spec_from_dict  # noqa: E402
from deltaquad.campaign.worker import code_version, job, pack, run_one  # noqa: E402


def _jobs(spec: Path, n: int, duration: float | None) -> list[dict]:
    """``n`` runs spread evenly over ``spec``'s runs (every k-th), with ``duration`` [s]
    set on each when given."""
    data = tomllib.loads(spec.read_text())
    if duration is not None:
        data["set"] = [*data.get("set", []), f"duration = {duration!r}"]
    s = spec_from_dict(data, spec)
    code = code_version()
    runs = s.runs(code)
    if n > len(runs):
        raise SystemExit(f"--runs = {n} is invalid: {spec.name} has {len(runs)} runs")
    step = len(runs) / n
    return [job(runs[int(i * step)], s.name, code) for i in range(n)]


class _Rows:
    """The engine's store, in memory: the rows as they arrive."""

    def __init__(self):
        self.rows: list[dict] = []

    def write(self, row: dict) -> None:
        self.rows.append(row)


def _cpu(pids) -> float:
    total = 0.0
    for p in pids:
        t = psutil.Process(p).cpu_times()
        total += t.user + t.system
    return total


def _warm() -> int:
    import deltaquad.campaign.worker  # noqa: F401
    import deltaquad.sim.runner  # noqa: F401

    return os.getpid()


def _dask(jobs: list[dict], workers: int, config: dict | None, cap: int | None) -> dict:
    from dask.distributed import Client

    env = dict(os.environ)
    t0 = time.perf_counter()
    cluster = engine.local_cluster(workers, config)
    client = Client(cluster)
    try:
        pids = list(client.run(_warm).values())
        client.run(run_one, jobs[0])  # the same warm-up as the serial loop had, on every worker
        startup = time.perf_counter() - t0
        me = [os.getpid()]
        w0, c0, t0 = _cpu(pids), _cpu(me), time.perf_counter()
        rows = _Rows()
        engine.execute(jobs, rows, client=client, max_runs_per_task=cap)
        wall = time.perf_counter() - t0
        w1, c1 = _cpu(pids), _cpu(me)
    finally:
        client.close()
        cluster.close()
        os.environ.clear()  # the nanny writes its pre-spawn environment into this process's
        os.environ.update(env)
    return {"wall": wall, "rows": rows.rows, "startup": startup, "workers_cpu": w1 - w0, "client_cpu": c1 - c0}


def _row_of(j: dict) -> dict:
    """A run's row without the flight (the identity and parameters, 40 metrics)."""
    from deltaquad.campaign.worker import base_row

    row = base_row(j)
    row.update({f"metric_{i}": 1.0 for i in range(40)}, status="ok")
    return row


def _rows_of(jobs: bytes) -> list[dict]:
    """``run_batch`` without the flights."""
    import pickle

    return [_row_of(j) for j in pickle.loads(jobs)]


# engine.CLUSTER_CONFIG in groups, each measured alone over Dask's defaults
_GROUPS = {"profiler": "distributed.worker.profile.", "event-loop tick": "distributed.admin.tick.",
           "system monitor": "distributed.admin.system-monitor.", "memory monitors": "distributed.worker.memory."}


def _dask_machinery(jobs: list[dict], workers: int, seconds: float, tasks: int) -> None:
    """Dask's own CPU time, without flights: an idle cluster for ``seconds`` (% of a CPU
    per worker process and in this process) with Dask's default settings, with each group
    of the engine's settings alone, and with all of them; then, for the defaults and the
    engine's settings, ``tasks`` runs' worth of tasks that carry real jobs and return
    row-sized results, one and four runs per task (CPU time per run)."""
    from dask.distributed import Client

    jobs = (jobs * (tasks // len(jobs) + 1))[:tasks]
    configs = [("Dask defaults", {}, True)]
    configs += [(f"{g} setting alone", {k: v for k, v in engine.CLUSTER_CONFIG.items() if k.startswith(prefix)}, False)
                for g, prefix in _GROUPS.items()]
    configs += [("the engine's settings", None, True)]
    for name, cfg, with_tasks in configs:
        env = dict(os.environ)
        cluster = engine.local_cluster(workers, cfg)
        client = Client(cluster)
        try:
            pids, me = list(client.run(_warm).values()), [os.getpid()]
            time.sleep(1.0)
            c0 = {p: _cpu([p]) for p in pids + me}
            t0 = time.perf_counter()
            time.sleep(seconds)
            dt = time.perf_counter() - t0
            idle = {p: 100 * (_cpu([p]) - c0[p]) / dt for p in pids + me}
            per_run = []
            for k in ((1, 4) if with_tasks else ()):
                w0, m0 = _cpu(pids), _cpu(me)
                batches = [pack(jobs[i:i + k]) for i in range(0, len(jobs), k)]  # as the engine sends them
                futs = client.map(_rows_of, batches, key=[f"machinery-{k}-{i}" for i in range(len(batches))])
                client.gather(futs)
                per_run.append((1e3 * (_cpu(pids) - w0) / len(jobs), 1e3 * (_cpu(me) - m0) / len(jobs)))
                del futs
        finally:
            client.close()
            cluster.close()
            os.environ.clear()
            os.environ.update(env)
        line = (f"  {name:28s} idle: {', '.join(f'{idle[p]:.1f}' for p in pids)} % of a CPU per worker, "
                f"{idle[me[0]]:.1f} % in this process")
        if per_run:
            line += (f"; per run, tasks of 1: {per_run[0][0]:.2f} ms workers + {per_run[0][1]:.2f} ms this process, "
                     f"tasks of 4: {per_run[1][0]:.2f} + {per_run[1][1]:.2f} ms")
        print(line + f" (load {os.getloadavg()[0]:.2f})", flush=True)


def _summary(rows: list[dict], wall: float, extra: dict[str, float]) -> dict:
    n = len(rows)
    run_cpu = sum(r["cpu_time_s"] for r in rows)
    out = {"runs": n, "wall_s": wall, "runs_per_min": 60 * n / wall,
           "run_cpu_s": run_cpu / n, "median_run_cpu_s": statistics.median(r["cpu_time_s"] for r in rows),
           "median_run_wall_s": statistics.median(r["wall_time_s"] for r in rows)}
    for k, v in extra.items():
        out[k] = v / n
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, default=ROOT / "campaigns" / "payload-robustness.toml")
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--duration", type=float, help="simulated seconds per run after the settle (default: the spec's)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dask-defaults", action="store_true",
                    help="also fly the runs on a cluster with Dask's default settings (engine.CLUSTER_CONFIG off)")
    ap.add_argument("--single-run-tasks", action="store_true",
                    help="also fly the runs on the campaign's cluster one run per task (no batching)")
    ap.add_argument("--machinery", type=float, metavar="S",
                    help="only measure Dask's own CPU time: an idle cluster for S seconds, then empty tasks")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    if not 1 <= args.rounds <= args.runs:
        raise SystemExit(f"--rounds = {args.rounds} is invalid: must be within [1, --runs]")
    jobs = _jobs(args.spec, args.runs, args.duration)
    if args.machinery is not None:
        print(f"Dask's own CPU time, {args.workers} workers, {os.cpu_count()} CPUs, load average "
              f"{os.getloadavg()[0]:.2f} (1 min)")
        _dask_machinery(jobs, args.workers, args.machinery, 400)
        return 0
    load0 = os.getloadavg()
    chunks = [jobs[i::args.rounds] for i in range(args.rounds)]
    dask_modes = {"dask": (None, None), "dask_single": (None, 1), "dask_defaults": ({}, 1)}
    modes = ["serial", "plain", "dask"] + (["dask_single"] if args.single_run_tasks else []) + \
        (["dask_defaults"] if args.dask_defaults else [])
    got = {m: {"wall": 0.0, "rows": [], "workers_cpu": 0.0, "client_cpu": 0.0, "startup": 0.0} for m in modes}

    run_one(jobs[0])  # warm this process (imports, first model build) like the workers below
    ctx = mp.get_context("spawn")  # the workers' way: a fresh interpreter, the model built inside
    with ctx.Pool(args.workers) as pool:
        pool.map(run_one, [jobs[0]] * args.workers)  # warm every process like the others
        pool_pids = [p.pid for p in mp.active_children()]
        for chunk in chunks:
            t0 = time.perf_counter()
            rows = [run_one(j) for j in chunk]
            got["serial"]["wall"] += time.perf_counter() - t0
            got["serial"]["rows"] += rows
            c0, t0 = _cpu(pool_pids), time.perf_counter()
            rows = pool.map(run_one, chunk, chunksize=1)
            got["plain"]["wall"] += time.perf_counter() - t0
            got["plain"]["workers_cpu"] += _cpu(pool_pids) - c0
            got["plain"]["rows"] += rows
            for m in modes[2:]:
                r = _dask(chunk, args.workers, *dask_modes[m])
                for k in ("wall", "workers_cpu", "client_cpu", "startup"):
                    got[m][k] += r[k]
                got[m]["rows"] += r["rows"]
    load1 = os.getloadavg()

    by_id = {r["run_id"]: r["max_attitude_error_deg"] for r in got["serial"]["rows"]}
    for m in modes:
        rows = got[m]["rows"]
        assert len(rows) == len(jobs) and all(r["status"] == "ok" for r in rows), \
            [r.get("error") for r in rows if r["status"] != "ok"]
    same = all({r["run_id"]: r["max_attitude_error_deg"] for r in got[m]["rows"]} == by_id for m in modes)
    res = {"spec": args.spec.name, "runs": len(jobs), "rounds": args.rounds, "workers": args.workers,
           "cpus": os.cpu_count(), "load_before": list(load0), "load_after": list(load1), "same_results": same,
           "runs_per_task_first": engine.runs_per_task(len(chunks[0]), args.workers)}
    res["serial"] = _summary(got["serial"]["rows"], got["serial"]["wall"], {})
    pl = got["plain"]
    res["plain"] = _summary(pl["rows"], pl["wall"], {"other_cpu_s": pl["workers_cpu"] - sum(r["cpu_time_s"] for r in pl["rows"])})
    for m in modes[2:]:
        g = got[m]
        res[m] = _summary(g["rows"], g["wall"], {"worker_other_cpu_s": g["workers_cpu"] - sum(r["cpu_time_s"] for r in g["rows"]),
                                                 "client_cpu_s": g["client_cpu"]})
        res[m]["startup_s"] = g["startup"]
        res[m]["cpu_per_run_s"] = res[m]["run_cpu_s"] + res[m]["worker_other_cpu_s"] + res[m]["client_cpu_s"]
    s = res["serial"]
    res["plain"]["cpu_per_run_s"] = res["plain"]["run_cpu_s"] + res["plain"]["other_cpu_s"]
    for m in modes[1:]:
        res[m]["ratio"] = s["wall_s"] / res[m]["wall_s"]
        # this mode's CPU time per run (every process) over the plain processes': Dask's
        # overhead as CPU time, which the load moves less than the wall time
        res[m]["cpu_vs_plain"] = res[m]["cpu_per_run_s"] / res["plain"]["cpu_per_run_s"]
    for m in modes[2:]:
        res[m]["of_plain"] = res["plain"]["wall_s"] / res[m]["wall_s"]

    dur = f"{args.duration:g} s + settle" if args.duration is not None else "the spec's"
    print(f"campaign benchmark: {len(jobs)} runs of {args.spec.name} ({dur} flights) in {args.rounds} rounds, "
          f"{args.workers} workers, {res['runs_per_task_first']} runs per task at first, {os.cpu_count()} CPUs, load average before {load0[0]:.2f} / after {load1[0]:.2f} "
          f"(1 min)")
    print(f"  {'mode':34s} {'runs/min':>9s} {'ratio':>6s} {'run CPU':>8s} {'+ other CPU per run':>22s} "
          f"{'CPU/run vs plain':>16s}")
    print(f"  {'serial loop in this process':34s} {s['runs_per_min']:9.1f} {1.0:6.2f} {s['run_cpu_s']:8.3f}")
    p = res["plain"]
    print(f"  {f'{args.workers} plain processes (ceiling)':34s} {p['runs_per_min']:9.1f} {p['ratio']:6.2f} "
          f"{p['run_cpu_s']:8.3f} {p['other_cpu_s']:+10.4f} {'':11s} {p['cpu_vs_plain']:16.2f}")
    for m in modes[2:]:
        d = res[m]
        name = f"Dask, {args.workers} workers" + {"dask": "", "dask_single": ", 1 run per task",
                                                  "dask_defaults": " (Dask defaults)"}[m]
        print(f"  {name:34s} {d['runs_per_min']:9.1f} {d['ratio']:6.2f} {d['run_cpu_s']:8.3f} "
              f"{d['worker_other_cpu_s']:+.4f} wk {d['client_cpu_s']:+.4f} cl {d['cpu_vs_plain']:12.2f}"
              f"   {d['of_plain']:.0%} of the ceiling; start-up {d['startup_s']:.1f} s apart")
    print("  (run CPU: the run's thread [s]; other: the rest of the worker processes (wk) and of this process, "
          "the client, scheduler and nannies (cl), per run; CPU/run vs plain: run + other CPU over the plain processes')")
    print(f"  goal >= 1.8x on 2 cores: Dask {res['dask']['ratio']:.2f}x; same results in every mode: {same}")
    autogroup = Path("/proc/sys/kernel/sched_autogroup_enabled")
    if autogroup.is_file() and autogroup.read_text().strip() == "1":
        res["autogroup"] = True
        print("  (kernel autogroup scheduling is on: under load, this session's processes share one fair share)")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
