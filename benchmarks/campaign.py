"""Campaign benchmark: runs per minute on a Dask LocalCluster of N single-threaded worker
processes (the campaign engine) against a plain serial loop over the same runs in this
process, as a ratio (goal >= 1.8x with 2 workers on 2 cores), with N plain processes
(``multiprocessing``, no Dask: what N CPUs of this machine give at all, the ceiling) beside
them.

The runs are a campaign's: by default ``--rounds`` x ``--runs-per-round`` runs spread
evenly over the shipped ``campaigns/payload-robustness.toml`` (21 s flights: the thesis
arm move after a 15 s hover, three controllers, payloads, wind, turbulence and sensor
noise). Each run is the campaign worker's own function (``deltaquad.campaign.worker.
run_one``: rebuild the scenario, build the model, fly, make the row) in every mode, so
every mode does the same work; the Dask mode goes through the campaign engine
(``engine.execute``: its order of the runs, its tasks, its window of tasks in flight) on a
cluster made by ``engine.local_cluster``; nothing is written to disk, so the figure is the
engine's, not the disk's. The rows are checked equal run for run across the modes.

Method:

- Paired, interleaved rounds. Round i flies its own share of the runs in every mode, one
  mode after the other, in the order serial, Dask, plain in even rounds and plain, Dask,
  serial in odd ones (ABBA), so a drift of the machine's speed (a virtual machine's host,
  other users) falls on the modes alike. Each round gives a paired ratio (the serial
  loop's wall time over the mode's, same runs, minutes apart); the figure is the median
  of those ratios, with their range, beside the pooled ratio (all serial time over all of
  the mode's time).
- What is timed: from handing the round's runs over to the last row back (the serial
  loop: its loop; Dask: ``engine.execute`` on a running cluster; plain: ``Pool.map``).
  Outside the timed part, reported apart: every Dask turn has a fresh cluster (so no idle
  cluster shares the CPUs with the other modes), whose start-up (``LocalCluster`` and
  ``Client``) and one warm-up run on every worker (imports, MuJoCo's first model) come
  before the clock starts; the serial loop and the plain processes have the same warm-up
  run once. A campaign pays the start-up and the warm-up once: the figure for all the
  runs as one campaign with them counted is printed too.
- Where Dask's wall time goes, per run: the workers' busy time from Dask's task stream
  (the compute of each task) split into the runs themselves and the rest of each task,
  and the workers' idle time before their first task, between tasks and at the end of the
  round (the tail). The ratio is the product ``N x busy share x (serial run time / the
  mode's run time)``, and the run-time factor is split into the run's CPU time (the
  thread that flew it) and its wall time over its CPU time (time the run's thread waited
  for a CPU).
- CPU time per run in every process of every mode: the run's own thread (its row's
  ``cpu_time_s``), the rest of the worker processes (Dask's threads, the task's
  unpickling), and this process (the client, the scheduler and the nannies of the local
  cluster); minor page faults and involuntary context switches (every thread) per run.
  The load average before and after is printed, and Linux's autogroup scheduling when on.

    .venv/bin/python benchmarks/campaign.py [--rounds 6] [--runs-per-round 30] [--duration S]
        [--workers 2] [--spec campaigns/payload-robustness.toml] [--no-plain] [--json out.json]
    .venv/bin/python benchmarks/campaign.py --machinery S

The last line printed is the summary (``campaign benchmark summary: ...``).

``--machinery S`` measures only Dask's own CPU time: an idle cluster for S seconds with
Dask's default settings, with each group of the engine's settings alone and with all of
them, and 400 runs' worth of empty tasks carrying real jobs, in tasks of 1 and of 4 runs.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import pickle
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
        raise SystemExit(f"--rounds x --runs-per-round = {n} is invalid: {spec.name} has {len(runs)} runs")
    step = len(runs) / n
    return [job(runs[int(i * step)], s.name, code) for i in range(n)]


class _Rows:
    """The engine's store, in memory: the rows as they arrive."""

    def __init__(self):
        self.rows: list[dict] = []

    def write(self, row: dict) -> None:
        self.rows.append(row)


def _stat(pids) -> dict:
    """CPU time [s], minor page faults and involuntary context switches of the processes
    ``pids``, summed."""
    out = {"cpu": 0.0, "minflt": 0, "nivcsw": 0}
    for p in pids:
        proc = psutil.Process(p)
        t = proc.cpu_times()
        out["cpu"] += t.user + t.system
        try:  # Linux: field 10 of /proc/PID/stat (the whole process; after the command's closing parenthesis
            # field 3 is index 0), and every thread's involuntary switches (/proc/PID/status has the main thread's)
            out["minflt"] += int(Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[7])
            for task in Path(f"/proc/{p}/task").iterdir():
                for line in (task / "status").read_text().splitlines():
                    if line.startswith("nonvoluntary_ctxt_switches:"):
                        out["nivcsw"] += int(line.split()[1])
        except (OSError, IndexError, ValueError):
            out["minflt"] = out["nivcsw"] = float("nan")
    return out


def _delta(a: dict, b: dict) -> dict:
    return {k: b[k] - a[k] for k in a}


def _warm() -> int:
    import deltaquad.campaign.worker  # noqa: F401
    import deltaquad.sim.runner  # noqa: F401

    return os.getpid()


def _timeline(stream: list[dict], workers: list[str], t0: float, t1: float) -> dict:
    """The workers' busy and idle time [s] in the interval [``t0``, ``t1``] (epoch seconds)
    from Dask's task stream: busy (the compute of each task), idle before the first task
    (lead), between tasks (gaps) and after the last (tail)."""
    spans: dict[str, list[tuple[float, float]]] = {w: [] for w in workers}
    for rec in stream:
        for ss in rec.get("startstops", ()):
            if ss.get("action") == "compute":
                spans.setdefault(rec["worker"], []).append((ss["start"], ss["stop"]))
    out = {"busy": 0.0, "lead": 0.0, "gaps": 0.0, "tail": 0.0}
    for w, iv in spans.items():
        if not iv:
            out["lead"] += t1 - t0
            continue
        iv.sort()
        out["busy"] += sum(b - a for a, b in iv)
        out["lead"] += max(0.0, iv[0][0] - t0)
        out["gaps"] += sum(max(0.0, iv[k + 1][0] - iv[k][1]) for k in range(len(iv) - 1))
        out["tail"] += max(0.0, t1 - iv[-1][1])
    return out


def _serial(chunk: list[dict]) -> dict:
    me = [os.getpid()]
    s0, t0 = _stat(me), time.perf_counter()
    rows = [run_one(j) for j in chunk]
    wall = time.perf_counter() - t0
    s1 = _stat(me)
    return {"wall": wall, "rows": rows, "run_procs": _delta(s0, s1), "main": _delta(s0, s1), "serial": True}


def _plain(chunk: list[dict], pool, pool_pids: list[int]) -> dict:
    me = [os.getpid()]
    w0, m0, t0 = _stat(pool_pids), _stat(me), time.perf_counter()
    rows = pool.map(run_one, chunk, chunksize=1)
    wall = time.perf_counter() - t0
    w1, m1 = _stat(pool_pids), _stat(me)
    return {"wall": wall, "rows": rows, "run_procs": _delta(w0, w1), "main": _delta(m0, m1)}


def _dask(chunk: list[dict], client, worker_pids: list[int]) -> dict:
    from dask.distributed import get_task_stream

    me = [os.getpid()]
    rows = _Rows()
    with get_task_stream(client) as ts:
        w0, m0, e0, t0 = _stat(worker_pids), _stat(me), time.time(), time.perf_counter()
        engine.execute(chunk, rows, client=client)
        wall = time.perf_counter() - t0
        w1, m1, e1 = _stat(worker_pids), _stat(me), time.time()
    tl = _timeline(ts.data, list(client.scheduler_info()["workers"]), e0, e1)
    return {"wall": wall, "rows": rows.rows, "run_procs": _delta(w0, w1), "main": _delta(m0, m1), "timeline": tl}


def _start_cluster(workers: int, warm_job: dict):
    """The engine's local cluster and a client on it; the start-up and warm-up times [s]
    and the worker processes' ids."""
    from dask.distributed import Client

    t0 = time.perf_counter()
    cluster = engine.local_cluster(workers)
    client = Client(cluster)
    pids = list(client.run(_warm).values())
    startup = time.perf_counter() - t0
    t0 = time.perf_counter()
    client.run(run_one, warm_job)  # one run on every worker at once: imports, MuJoCo's first model
    return cluster, client, pids, startup, time.perf_counter() - t0


def _row_of(j: dict) -> dict:
    """A run's row without the flight (the identity and parameters, 40 metrics)."""
    from deltaquad.campaign.worker import base_row

    row = base_row(j)
    row.update({f"metric_{i}": 1.0 for i in range(40)}, status="ok")
    return row


def _rows_of(jobs: bytes) -> list[dict]:
    """``run_batch`` without the flights."""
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
        cluster = engine.local_cluster(workers, cfg)
        client = Client(cluster)
        try:
            pids, me = list(client.run(_warm).values()), [os.getpid()]
            time.sleep(1.0)
            c0 = {p: _stat([p])["cpu"] for p in pids + me}
            t0 = time.perf_counter()
            time.sleep(seconds)
            dt = time.perf_counter() - t0
            idle = {p: 100 * (_stat([p])["cpu"] - c0[p]) / dt for p in pids + me}
            per_run = []
            for k in ((1, 4) if with_tasks else ()):
                w0, m0 = _stat(pids)["cpu"], _stat(me)["cpu"]
                batches = [pack(jobs[i:i + k]) for i in range(0, len(jobs), k)]  # as the engine sends them
                futs = client.map(_rows_of, batches, key=[f"machinery-{k}-{i}" for i in range(len(batches))])
                client.gather(futs)
                per_run.append((1e3 * (_stat(pids)["cpu"] - w0) / len(jobs), 1e3 * (_stat(me)["cpu"] - m0) / len(jobs)))
                del futs
        finally:
            engine.close_cluster(client, cluster)  # the environment as it was before the cluster
        line = (f"  {name:28s} idle: {', '.join(f'{idle[p]:.1f}' for p in pids)} % of a CPU per worker, "
                f"{idle[me[0]]:.1f} % in this process")
        if per_run:
            line += (f"; per run, tasks of 1: {per_run[0][0]:.2f} ms workers + {per_run[0][1]:.2f} ms this process, "
                     f"tasks of 4: {per_run[1][0]:.2f} + {per_run[1][1]:.2f} ms")
        print(line + f" (load {os.getloadavg()[0]:.2f})", flush=True)


def _sum(turns: list[dict], key: str) -> float:
    return sum(t[key] for t in turns)


def _mode_figures(turns: list[dict], workers: int) -> dict:
    """Pooled figures of one mode over its turns (per run: seconds)."""
    rows = [r for t in turns for r in t["rows"]]
    n = len(rows)
    wall = _sum(turns, "wall")
    run_wall = sum(r["wall_time_s"] for r in rows)
    run_cpu = sum(r["cpu_time_s"] for r in rows)
    procs = {k: sum(t["run_procs"][k] for t in turns) for k in ("cpu", "minflt", "nivcsw")}
    main = {k: sum(t["main"][k] for t in turns) for k in ("cpu", "minflt", "nivcsw")}
    out = {"runs": n, "wall_s": wall, "runs_per_min": 60 * n / wall, "run_wall_s": run_wall / n,
           "run_cpu_s": run_cpu / n, "minflt_per_run": procs["minflt"] / n, "nivcsw_per_run": procs["nivcsw"] / n,
           "walls": [t["wall"] for t in turns]}
    if "serial" in turns[0]:  # the serial loop: this process is the run's
        out["main_other_cpu_s"] = (main["cpu"] - run_cpu) / n
        out["busy_share"] = run_wall / wall
    else:
        out["worker_other_cpu_s"] = (procs["cpu"] - run_cpu) / n
        out["main_cpu_s"] = main["cpu"] / n
        out["busy_share"] = run_wall / (workers * wall)
    if "timeline" in turns[0]:
        tl = {k: sum(t["timeline"][k] for t in turns) for k in turns[0]["timeline"]}
        cap = sum(tl.values())
        out["timeline_s"] = {k: v / n for k, v in tl.items()}  # per run
        out["task_other_s"] = (tl["busy"] - run_wall) / n  # in a task, outside its runs (unpickling the jobs)
        out["share"] = {k: v / cap for k, v in tl.items()}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, default=ROOT / "campaigns" / "payload-robustness.toml")
    ap.add_argument("--rounds", type=int, default=6, help="paired rounds (default 6)")
    ap.add_argument("--runs-per-round", type=int, default=30, help="runs each mode flies in a round (default 30)")
    ap.add_argument("--duration", type=float, help="simulated seconds per run after the settle (default: the spec's)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-plain", action="store_true", help="leave out the plain processes (the ceiling)")
    ap.add_argument("--machinery", type=float, metavar="S",
                    help="only measure Dask's own CPU time: an idle cluster for S seconds, then empty tasks")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args(argv)
    if not 1 <= args.rounds <= 1000:
        raise SystemExit(f"--rounds = {args.rounds} is invalid: must be within [1, 1000]")
    if not 1 <= args.runs_per_round <= 100000:
        raise SystemExit(f"--runs-per-round = {args.runs_per_round} is invalid: must be within [1, 100000]")
    if not 1 <= args.workers <= 1024:
        raise SystemExit(f"--workers = {args.workers} is invalid: must be within [1, 1024]")
    jobs = _jobs(args.spec, args.rounds * args.runs_per_round, args.duration)
    if args.machinery is not None:
        print(f"Dask's own CPU time, {args.workers} workers, {os.cpu_count()} CPUs, load average "
              f"{os.getloadavg()[0]:.2f} (1 min)")
        _dask_machinery(jobs, args.workers, args.machinery, 400)
        return 0
    load0 = os.getloadavg()
    chunks = [jobs[i::args.rounds] for i in range(args.rounds)]
    modes = ["serial", "dask"] + ([] if args.no_plain else ["plain"])
    turns: dict[str, list[dict]] = {m: [] for m in modes}

    t0 = time.perf_counter()
    run_one(jobs[0])  # warm this process (imports, first model build) like the workers below
    warm_serial = time.perf_counter() - t0
    starts: list[tuple[float, float]] = []  # each Dask turn's cluster start-up and warm-up [s]
    ctx = mp.get_context("spawn")  # the workers' way: a fresh interpreter, the model built inside
    pool = ctx.Pool(args.workers) if "plain" in modes else None
    try:
        pool_pids = []
        if pool is not None:
            pool.map(run_one, [jobs[0]] * args.workers, chunksize=1)  # warm every process like the others
            pool_pids = [p.pid for p in mp.active_children()]
        for i, chunk in enumerate(chunks):
            order = modes if i % 2 == 0 else modes[::-1]
            for m in order:
                if m == "serial":
                    turns[m].append(_serial(chunk))
                elif m == "dask":
                    cluster, client, dask_pids, startup, warm = _start_cluster(args.workers, jobs[0])
                    try:
                        turns[m].append(_dask(chunk, client, dask_pids))
                    finally:
                        engine.close_cluster(client, cluster)  # and this process's environment back
                    starts.append((startup, warm))
                else:
                    turns[m].append(_plain(chunk, pool, pool_pids))
            r = turns["serial"][-1]["wall"] / turns["dask"][-1]["wall"]
            print(f"  round {i + 1}/{args.rounds}: {len(chunk)} runs, " + ", ".join(
                f"{m} {turns[m][-1]['wall']:.1f} s" for m in order) + f"; Dask {r:.2f}x (load {os.getloadavg()[0]:.2f})",
                file=sys.stderr, flush=True)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    load1 = os.getloadavg()

    by_id = {r["run_id"]: r["max_attitude_error_deg"] for r in (x for t in turns["serial"] for x in t["rows"])}
    for m in modes:
        rows = [r for t in turns[m] for r in t["rows"]]
        assert len(rows) == len(jobs) and all(r["status"] == "ok" for r in rows), \
            [r.get("error") for r in rows if r["status"] != "ok"]
    same = all({r["run_id"]: r["max_attitude_error_deg"] for t in turns[m] for r in t["rows"]} == by_id for m in modes)
    res = {"spec": args.spec.name, "runs": len(jobs), "rounds": args.rounds, "runs_per_round": args.runs_per_round,
           "workers": args.workers, "cpus": os.cpu_count(), "load_before": list(load0), "load_after": list(load1),
           "same_results": same, "startup_s": statistics.median(a for a, _ in starts),
           "warmup_dask_s": statistics.median(b for _, b in starts), "warmup_serial_s": warm_serial}
    for m in modes:
        res[m] = _mode_figures(turns[m], args.workers)
    s = res["serial"]
    for m in modes[1:]:
        d = res[m]
        paired = [a / b for a, b in zip(s["walls"], d["walls"])]
        d["paired_ratios"] = paired
        d["ratio_median"] = statistics.median(paired)
        d["ratio_pooled"] = s["wall_s"] / d["wall_s"]
        # ratio = N x busy share x run-time factor / the serial loop's busy share (an identity)
        d["run_time_factor"] = s["run_wall_s"] / d["run_wall_s"]
        d["run_cpu_factor"] = s["run_cpu_s"] / d["run_cpu_s"]
        d["run_wait_factor"] = d["run_time_factor"] / d["run_cpu_factor"]
    # one campaign of all the runs: the serial loop with its warm-up run against one cluster start-up and warm-up
    res["dask"]["ratio_with_startup"] = (s["wall_s"] + warm_serial) / (res["dask"]["wall_s"] + res["startup_s"] +
                                                                       res["warmup_dask_s"])
    job_bytes = len(pickle.dumps(jobs[0], protocol=pickle.HIGHEST_PROTOCOL))
    row0 = turns["dask"][0]["rows"][0]
    t0 = time.perf_counter()
    for _ in range(200):
        pickle.loads(pickle.dumps(row0, protocol=pickle.HIGHEST_PROTOCOL))
    res["row_pickle_ms"] = (time.perf_counter() - t0) / 200 * 1e3
    res["row_bytes"] = len(pickle.dumps(row0, protocol=pickle.HIGHEST_PROTOCOL))
    res["job_bytes"] = job_bytes

    _print(res, args, modes)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0


def _print(res: dict, args, modes: list[str]) -> None:
    s, d = res["serial"], res["dask"]
    w = args.workers
    dur = f"{args.duration:g} s + settle" if args.duration is not None else "the spec's"
    print(f"campaign benchmark: {res['runs']} runs of {res['spec']} ({dur} flights), {args.rounds} paired rounds of "
          f"{args.runs_per_round} runs (order serial, Dask, plain / plain, Dask, serial), {w} workers, "
          f"{res['cpus']} CPUs, load average {res['load_before'][0]:.2f} before / {res['load_after'][0]:.2f} after (1 min)")
    print(f"  not timed: a fresh cluster for every Dask turn, its start-up {res['startup_s']:.2f} s and one warm-up run "
          f"on every worker {res['warmup_dask_s']:.2f} s (medians), the serial loop's warm-up run {res['warmup_serial_s']:.2f} s; "
          f"all {res['runs']} runs as one campaign with one start-up and warm-up counted: Dask {d['ratio_with_startup']:.2f}x")
    names = {"serial": "serial loop in this process", "dask": f"Dask, {w} workers (the engine)",
             "plain": f"{w} plain processes (ceiling)"}
    print(f"  {'mode':32s} {'runs/min':>8s} {'paired ratio: median [range]':>30s} {'pooled':>7s}")
    print(f"  {names['serial']:32s} {s['runs_per_min']:8.1f}")
    for m in modes[1:]:
        x = res[m]
        rng = f"{x['ratio_median']:.2f}x [{min(x['paired_ratios']):.2f}-{max(x['paired_ratios']):.2f}]"
        print(f"  {names[m]:32s} {x['runs_per_min']:8.1f} {rng:>30s} {x['ratio_pooled']:6.2f}x")
    print("  per run                      run wall  run CPU  wait/CPU  busy share  minor faults  invol. switches  other CPU")
    for m in modes:
        x = res[m]
        if m == "serial":
            other = f"this process {1e3 * x['main_other_cpu_s']:.1f} ms"
        else:
            other = f"workers {1e3 * x['worker_other_cpu_s']:.1f} ms, this process {1e3 * x['main_cpu_s']:.1f} ms"
        print(f"  {m:28s} {x['run_wall_s']:8.3f} {x['run_cpu_s']:8.3f} {x['run_wall_s'] / x['run_cpu_s']:9.3f} "
              f"{x['busy_share']:11.3f} {x['minflt_per_run']:13.0f} {x['nivcsw_per_run']:16.0f}  {other}")
    tl = d["timeline_s"]
    sh = d["share"]
    print(f"  Dask workers' time per run: busy {1e3 * tl['busy']:.0f} ms ({sh['busy']:.1%}; of it outside the runs "
          f"{1e3 * d['task_other_s']:.1f} ms), idle before the first task {1e3 * tl['lead']:.1f} ms ({sh['lead']:.1%}), "
          f"between tasks {1e3 * tl['gaps']:.1f} ms ({sh['gaps']:.1%}), at the end of a round {1e3 * tl['tail']:.1f} ms "
          f"({sh['tail']:.1%})")
    for m in modes[1:]:
        x = res[m]
        print(f"  {m}: pooled {x['ratio_pooled']:.2f}x = {w} x {x['busy_share']:.3f} (workers busy with runs) x "
              f"{x['run_cpu_factor']:.3f} (run CPU, serial / {m}) x {x['run_wait_factor']:.3f} (run wall/CPU, serial / {m})"
              f" / {s['busy_share']:.3f} (serial loop busy with runs)")
    print(f"  a job pickles to {res['job_bytes'] / 1e3:.1f} kB, a row to {res['row_bytes'] / 1e3:.1f} kB "
          f"({1e3 * res['row_pickle_ms']:.0f} us to pickle and unpickle); same results in every mode: {res['same_results']}")
    autogroup = Path("/proc/sys/kernel/sched_autogroup_enabled")
    if autogroup.is_file() and autogroup.read_text().strip() == "1":
        res["autogroup"] = True
        print("  (kernel autogroup scheduling is on: under load, this session's processes share one fair share)")
    goal = "met" if d["ratio_median"] >= 1.8 else "not met"
    plain = (f"; {w} plain processes {res['plain']['ratio_median']:.2f}x "
             f"[{min(res['plain']['paired_ratios']):.2f}-{max(res['plain']['paired_ratios']):.2f}]") if "plain" in res else ""
    print(f"campaign benchmark summary: Dask {w} workers {d['ratio_median']:.2f}x the serial loop (median of "
          f"{args.rounds} paired rounds, range {min(d['paired_ratios']):.2f}-{max(d['paired_ratios']):.2f}, pooled "
          f"{d['ratio_pooled']:.2f}x){plain}; goal >= 1.8x {goal}; run CPU serial {s['run_cpu_s']:.3f} s, Dask "
          f"{d['run_cpu_s']:.3f} s; load {res['load_before'][0]:.2f}/{res['load_after'][0]:.2f}; start-up "
          f"{res['startup_s']:.1f} s + warm-up {res['warmup_dask_s']:.1f} s not timed")


if __name__ == "__main__":
    sys.exit(main())
