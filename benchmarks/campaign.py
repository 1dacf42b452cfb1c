"""Campaign benchmark: runs per minute on a Dask LocalCluster of N single-threaded worker
processes against a plain serial loop over the same runs in this process, as a ratio
(goal >= 1.8x with 2 workers on 2 cores). Each run is the worker's own function
(``deltaquad.campaign.worker.run_one``: build the model, fly, make the row) in both
cases; nothing is written to disk, so the figure is the engine's, not the disk's.

The machine's own ceiling is measured in the same run: the same runs over N plain
processes (``multiprocessing``, no Dask, no scheduler), so that the ratio the engine reaches
can be read against what N CPUs of this machine give at all (on a virtual machine two vCPUs
need not give twice the work of one: a run's CPU time grows when both are busy).

The cluster is started and every worker warmed (deltaquad imported) before the clock
starts; the start-up time is reported apart, and so is the ratio with it included.
The load average before and after is printed: on a shared machine it explains a low
ratio. So does Linux's autogroup scheduling (printed when on): the CPU is shared fairly
between sessions first, so on a loaded machine the workers, which are in the campaign's
session, split that one session's share instead of adding a core each.

    .venv/bin/python benchmarks/campaign.py [--runs 24] [--duration 4] [--workers 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from deltaquad.campaign.engine import local_cluster  # noqa: E402
from deltaquad.campaign.spec import load_spec  # noqa: E402
from deltaquad.campaign.worker import code_version, job, run_one  # noqa: E402


def _jobs(n: int, duration: float) -> list[dict]:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "bench.toml"
        p.write_text(f'name = "bench"\nscenario = "{(ROOT / "scenarios" / "hover.toml").as_posix()}"\n'
                     f'set = ["duration = {duration!r}", "logging.chunk_s = 1.0"]\n'
                     f'[grid]\nseed = {{range = [1, {n + 1}]}}\n')
        spec = load_spec(p)
        code = code_version()
        return [job(r, spec.name, code) for r in spec.runs(code)]


def _warm() -> int:
    import deltaquad.campaign.worker  # noqa: F401
    import deltaquad.sim.runner  # noqa: F401

    return os.getpid()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--duration", type=float, default=4.0, help="simulated seconds per run")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    jobs = _jobs(args.runs, args.duration)
    load0 = os.getloadavg()

    run_one(jobs[0])  # warm this process (imports, first model build) like the workers below
    t0 = time.perf_counter()
    serial = [run_one(j) for j in jobs]
    t_serial = time.perf_counter() - t0
    assert all(r["status"] == "ok" for r in serial), [r["error"] for r in serial if r["status"] != "ok"]

    import multiprocessing as mp

    ctx = mp.get_context("spawn")  # the workers' way: a fresh interpreter, the model built inside
    with ctx.Pool(args.workers) as pool:
        pool.map(run_one, [jobs[0]] * args.workers)  # warm every process like the others
        t0 = time.perf_counter()
        plain = pool.map(run_one, jobs, chunksize=1)
        t_plain = time.perf_counter() - t0
    assert all(r["status"] == "ok" for r in plain)

    from dask.distributed import Client, as_completed

    t0 = time.perf_counter()
    cluster = local_cluster(args.workers)  # the campaign's own
    client = Client(cluster)
    client.run(_warm)
    client.run(run_one, jobs[0])  # the same warm-up as the serial loop had, on every worker
    t_start = time.perf_counter() - t0
    t0 = time.perf_counter()
    futs = client.map(run_one, jobs, key=[f"bench-{j['run_id']}" for j in jobs])
    rows = [f.result() for f in as_completed(futs)]
    t_dask = time.perf_counter() - t0
    client.close()
    cluster.close()
    load1 = os.getloadavg()
    assert len(rows) == len(jobs) and all(r["status"] == "ok" for r in rows)
    same = {r["run_id"]: r["max_attitude_error_deg"] for r in rows} == \
        {r["run_id"]: r["max_attitude_error_deg"] for r in serial}

    n = len(jobs)
    med = lambda rs: sorted(r["wall_time_s"] for r in rs)[len(rs) // 2]  # noqa: E731
    medc = lambda rs: sorted(r["cpu_time_s"] for r in rs)[len(rs) // 2]  # noqa: E731
    res = {
        "median_run_wall_s_serial": med(serial), "median_run_wall_s_dask": med(rows),
        "median_run_cpu_s_serial": medc(serial), "median_run_cpu_s_dask": medc(rows),
        "median_run_cpu_s_plain": medc(plain), "plain_processes_ratio": t_serial / t_plain,
        "ratio_of_plain": t_plain / t_dask,
        "runs": n, "sim_seconds_per_run": args.duration, "workers": args.workers, "cpus": os.cpu_count(),
        "serial_runs_per_min": 60 * n / t_serial, "dask_runs_per_min": 60 * n / t_dask,
        "ratio": t_serial / t_dask, "ratio_with_startup": t_serial / (t_dask + t_start),
        "cluster_startup_s": t_start, "serial_s": t_serial, "dask_s": t_dask,
        "same_results": same, "load_before": list(load0), "load_after": list(load1),
    }
    print(f"campaign benchmark: {n} runs of {args.duration:g} s sim (hover, every model on), "
          f"{os.cpu_count()} CPUs, load average before {load0[0]:.2f} / after {load1[0]:.2f} (1 min)")
    print(f"  serial loop in this process : {res['serial_runs_per_min']:7.1f} runs/min ({t_serial:.1f} s)")
    print(f"  Dask LocalCluster {args.workers} workers  : {res['dask_runs_per_min']:7.1f} runs/min ({t_dask:.1f} s), "
          f"cluster start-up {t_start:.1f} s apart")
    share_s = res["median_run_cpu_s_serial"] / res["median_run_wall_s_serial"]
    share_d = res["median_run_cpu_s_dask"] / res["median_run_wall_s_dask"]
    print(f"  median wall time of one run: serial {res['median_run_wall_s_serial']:.3f} s, on a worker "
          f"{res['median_run_wall_s_dask']:.3f} s; its CPU time: serial {res['median_run_cpu_s_serial']:.3f} s, "
          f"on a worker {res['median_run_cpu_s_dask']:.3f} s: a run got {share_s:.0%} of a CPU in the serial loop, "
          f"{share_d:.0%} on a worker")
    print(f"  {args.workers} plain processes (no Dask): {60 * n / t_plain:7.1f} runs/min ({t_plain:.1f} s), "
          f"a run's CPU time {res['median_run_cpu_s_plain']:.3f} s: the machine's ceiling "
          f"{res['plain_processes_ratio']:.2f}x")
    print(f"  ratio {res['ratio']:.2f}x (goal >= 1.8x on 2 cores); with start-up {res['ratio_with_startup']:.2f}x; "
          f"{res['ratio_of_plain']:.0%} of the plain processes' throughput; same results as the serial loop: {same}")
    autogroup = Path("/proc/sys/kernel/sched_autogroup_enabled")
    if autogroup.is_file() and autogroup.read_text().strip() == "1":
        res["autogroup"] = True
        print("  (kernel autogroup scheduling is on: under load, this session's processes share one fair share)")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
