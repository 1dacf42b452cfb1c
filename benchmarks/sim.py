"""Simulator benchmark: real-time factor of the full closed loop (every model on,
500 Hz control, the plant's default physics step (2 ms; ``--set physics.timestep=0.001``
for the 1 kHz fine plant), hover 20 s, log written to Parquet) against bare MuJoCo
stepping of the same model in the same run, printed as real-time factors and their ratio,
with the load average. Each round runs the loop (timed without the profile's clock reads)
and then bare ``mj_step`` from C++ on the same model, held at rest in the hover pose with
the arm loaded as in flight (deltaquad.sim.plant.bare_hover_data); the round with the best
ratio is kept. Wall-clock and CPU-time figures are both given: the CPU time of the loop's
thread (what the run takes with a core of its own and the Parquet writer, a background
thread, on the other: the "low load" figure on a shared machine), the writer's CPU time,
and both on one core; a last, profiled run splits the tick. The full loop's wall time is the
whole ``run_scenario`` call (model build, loop, the last Parquet parts); "the loop alone" is
the run's own ``real_time_factor`` (first tick to last). ``--pin CPU`` runs it all on one CPU;
``--set logging.part_s=2`` writes a part per 2 s chunk (the log's cost against its default
10 s parts).

The controller in the loop is the core FlightController with every part on
(``controller.kind = "ctf_l1"``: PID cascade, position loop, CTF on the Delta model,
L1), run by the C++ port (plant/include/dqp/flight_controller_port.hpp) inside the
loop; ``--controller stand-in`` runs the test-only Python hover controller instead. The controller's own
time is measured and reported apart.

    .venv/bin/python benchmarks/sim.py [--duration 20] [--repeat 3] [--controller cpp] [--pin CPU] [--set KEY=VALUE] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

from deltaquad import _plant  # noqa: E402
from deltaquad.sim.plant import bare_hover_data, build_model  # noqa: E402
from deltaquad.sim.runner import run_scenario  # noqa: E402
from deltaquad.sim.scenario import load_scenario  # noqa: E402

import hover_controller  # noqa: E402,F401  (the scenario's controller.entry)


def bare_mujoco(s, seconds: float) -> tuple[float, float, float]:
    """(C++ loop wall time, Python loop wall time, the C++ loop's CPU time) of mj_step on the
    same model, held at rest in the hover pose without contacts
    (deltaquad.sim.plant.bare_hover_data: gravity's generalized forces as constant applied forces)."""
    m = build_model(s)
    n = int(round(seconds / m.opt.timestep))
    d = bare_hover_data(s, m)
    t0, c0 = time.perf_counter(), time.thread_time()
    _plant.bare_step(m, d, n)
    t_c, cpu_c = time.perf_counter() - t0, time.thread_time() - c0
    assert abs(d.qpos[2] - s.initial.position[2]) < 0.5 and d.qpos[2] > 0.3, "bare model left hover"
    d = bare_hover_data(s, m)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    t_py = time.perf_counter() - t0
    return t_c, t_py, cpu_c


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--controller", choices=("cpp", "stand-in"), default="cpp",
                    help="cpp: the core FlightController in the C++ port (default); stand-in: the test-only "
                         "Python hover controller (the cost of a Python controller per step)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scenario override (e.g. physics.timestep=0.001: the 1 kHz fine plant)")
    ap.add_argument("--pin", type=int, metavar="CPU", help="run the whole benchmark (loop, log writer and bare "
                    "MuJoCo) on this one CPU (os.sched_setaffinity)")
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args(argv)
    if a.pin is not None:
        if a.pin not in os.sched_getaffinity(0):
            ap.error(f"--pin {a.pin} is invalid: must be one of the CPUs {sorted(os.sched_getaffinity(0))}")
        os.sched_setaffinity(0, {a.pin})
    ctrl = {"cpp": ["controller.kind=ctf_l1"],
            "stand-in": ["controller.kind=python", "controller.entry=hover_controller:factory"]}[a.controller]
    s = load_scenario(ROOT / "scenarios" / "hover.toml", [*ctrl, f"duration={a.duration}", "trajectory.settle=0.0",
                                                          *a.set])
    T = s.sim_duration
    ticks = int(round(T / s.physics.timestep))
    load0 = os.getloadavg()
    runs = []
    for _ in range(a.repeat):  # loop and bare interleaved: both see the same load
        with tempfile.TemporaryDirectory() as tmp:
            t0, c0, th0 = time.perf_counter(), time.process_time(), time.thread_time()
            m = run_scenario(s, tmp)  # timed without the profile's clock reads
            wall, cpu_all, cpu = time.perf_counter() - t0, time.process_time() - c0, time.thread_time() - th0
            assert m["termination"] == "completed", m["termination"]
        t_c, t_py, cpu_c = bare_mujoco(s, T)
        runs.append((wall, t_c, t_py, m["max_position_error_m"], cpu, cpu_c, cpu_all - cpu, m["wall_time_s"]))
    wall, t_c, _, err, _, _, _, wall_loop = min(runs, key=lambda r: r[0] / r[1])  # the round least disturbed
    t_py = min(r[2] for r in runs)
    cpu, cpu_c = min(((r[4], r[5]) for r in runs), key=lambda c: c[0] / c[1])
    cpu_writer = min(r[6] for r in runs)
    with tempfile.TemporaryDirectory() as tmp:  # the time split, from a run with the loop's own clocks on
        t0 = time.perf_counter()
        prof = run_scenario(s, tmp, profile=True)["profile"]
        wall_prof = time.perf_counter() - t0
    load1 = os.getloadavg()
    mj, ctl, loop = prof["seconds_mujoco"], prof["seconds_controller"], prof["seconds_cpp_loop"]
    models = loop - mj - ctl
    io = wall_prof - loop
    between = prof["seconds_wall"] - loop  # first tick to last, outside the C++ loop: Python, GIL waits
    us = lambda x: 1e6 * x / ticks  # noqa: E731
    out = {
        "sim_time_s": T, "physics_hz": 1 / s.physics.timestep, "control_hz": s.rates.control_hz,
        "rtf_full_loop": T / wall,
        "rtf_bare_mujoco_c": T / t_c,
        "rtf_bare_mujoco_python_loop": T / t_py,
        "ratio_full_to_bare": t_c / wall,
        "rtf_loop_alone": T / wall_loop, "ratio_loop_alone_to_bare": t_c / wall_loop,
        "controller": a.controller,
        "profiled_run": {"rtf_full_loop": T / wall_prof, "s_between_chunks": between,
                         "rtf_plant_without_controller": T / (wall_prof - ctl),
                         "ratio_cpp_plant_loop_to_its_own_mujoco": mj / (loop - ctl)},
        "us_per_tick": {"mujoco": us(mj), "environment_models_and_scheduler": us(models),
                        "controller": us(ctl), "python_log_io": us(io), "bare_mujoco": us(t_c)},
        "max_position_error_m": err,
        "delta_model": s.physics.delta_model,
        "model": {"nv": build_model(s).nv},
        "cpu_rtf_full_loop": T / cpu, "cpu_rtf_bare_mujoco_c": T / cpu_c, "cpu_ratio_full_to_bare": cpu_c / cpu,
        "cpu_s_log_writer_thread": cpu_writer, "cpu_rtf_full_loop_with_writer_on_the_same_core": T / (cpu + cpu_writer),
        "pinned_cpu": a.pin,
        "load_average": [load0[0], load1[0]],
    }
    print(f"simulator benchmark: hover {T:g} s, physics {out['physics_hz']:.0f} Hz ({s.physics.delta_model}, "
          f"nv {out['model']['nv']}), control {s.rates.control_hz:.0f} Hz, every model on, controller {a.controller}, "
          f"log to Parquet; best of {a.repeat}; {'pinned to CPU %d' % a.pin if a.pin is not None else 'not pinned'}")
    print(f"  load average {load0[0]:.2f} -> {load1[0]:.2f} on {os.cpu_count()} cores (shared machine: wall figures "
          "move with the load; the ratios are measured in the same rounds)")
    print(f"  REAL-TIME FACTOR (wall)   full closed loop {out['rtf_full_loop']:7.1f}x   bare MuJoCo "
          f"{out['rtf_bare_mujoco_c']:7.1f}x   RATIO {out['ratio_full_to_bare']:6.1%}")
    print(f"  the loop alone (wall, first tick to last: without the model build and the last parts' write) "
          f"{out['rtf_loop_alone']:.1f}x, {out['ratio_loop_alone_to_bare']:.1%} of bare")
    print(f"  REAL-TIME FACTOR (CPU)    full closed loop {out['cpu_rtf_full_loop']:7.1f}x   bare MuJoCo "
          f"{out['cpu_rtf_bare_mujoco_c']:7.1f}x   RATIO {out['cpu_ratio_full_to_bare']:6.1%}   (the loop's thread)")
    print(f"  bare MuJoCo mj_step, Python loop     {out['rtf_bare_mujoco_python_loop']:7.1f}x real time")
    print(f"  the log writer's thread: {cpu_writer:.3f} s CPU; loop and writer on one core: "
          f"{out['cpu_rtf_full_loop_with_writer_on_the_same_core']:.1f}x real time (CPU)")
    pr = out["profiled_run"]
    print(f"  profiled run (the loop's clocks on): {pr['rtf_full_loop']:.1f}x real time, minus the controller "
          f"{pr['rtf_plant_without_controller']:.1f}x; MuJoCo's share of (loop - controller) "
          f"{pr['ratio_cpp_plant_loop_to_its_own_mujoco']:.1%}")
    print(f"  between the chunks (the loop's wall minus its C++ time: takes, hand-off to the log writer, waits "
          f"for the GIL): {1e3 * between:.1f} ms per run")
    print("  per physics tick [us]: " + ", ".join(f"{k} {v:.2f}" for k, v in out["us_per_tick"].items()))
    print("  goal: >= 100x real time with every model on at low load")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
