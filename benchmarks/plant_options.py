"""Plant representation and physics options: cost against accuracy, side by side, in one run.

For each case of :data:`deltaquad.studies.dynamics.representation.CASES` (the Delta's
representation ``pairs`` / ``rods`` / ``lumped``, the step, the solver's iterations and
tolerance, the integrator):

- accuracy: the arm's reaction on the airframe (torque about its CoM, force) on the
  validation stand (the thesis move and the 2 Hz Lissajous, level) against the fine-step
  truth (``pairs`` at 10 us), RMS % of the truth, and the loop-closure gap;
- cost: bare mj_step of the hover scene (the scenario's model with the case's options,
  from C++) per simulated millisecond, and the full closed loop (hover, every model on,
  ctf_l1 in the C++ port, no log, model build included) as real-time factor, both on CPU
  time (the process's own: what one core given to the run would take; wall time on the
  shared machine counts the other jobs' share too); both as ratios against the
  1 kHz fine plant (``rods, 1 ms``) measured in the same run (the cases interleaved,
  round after round, the best round of each kept: a shared machine's load changes by the
  minute);
- the constraint solver's iterations per physics step in the closed loop (mean/max);
- with ``--ch6 KEY ...``: those thesis 6.1 runs flown on the default plant and on the
  1 kHz fine plant, their peak figures side by side.

The table of docs/simulator.md ("Representation and step") is this script's output.

    .venv/bin/python benchmarks/plant_options.py [--duration 10] [--repeat 2] [--ch6 6.5/ctf_l1 ...] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from deltaquad import _plant  # noqa: E402
from deltaquad.sim.params import PhysicsOptions  # noqa: E402
from deltaquad.sim.plant import bare_hover_data, build_model  # noqa: E402
from deltaquad.sim.runner import run_scenario  # noqa: E402
from deltaquad.sim.scenario import load_scenario  # noqa: E402
from deltaquad.studies.dynamics import representation as R  # noqa: E402

BASELINE = "rods, 1 ms"
_SOLVER = {"Newton": mujoco.mjtSolver.mjSOL_NEWTON, "CG": mujoco.mjtSolver.mjSOL_CG,
           "PGS": mujoco.mjtSolver.mjSOL_PGS}


def scenario_for(opts: PhysicsOptions, duration: float):
    """hover.toml (ctf_l1) with the case's step, integrator and representation."""
    return load_scenario(ROOT / "scenarios" / "hover.toml", [
        "controller.kind=ctf_l1", f"duration={duration}", f"physics.timestep={opts.timestep!r}",
        f"physics.integrator={opts.integrator}", f"physics.delta_model={opts.delta_model}"])


def model_for(s, opts: PhysicsOptions) -> mujoco.MjModel:
    """The scene of ``s`` with the case's solver settings and island switch (the scenario does not carry them)."""
    m = build_model(s)
    m.opt.solver = _SOLVER[opts.solver]
    m.opt.iterations = opts.iterations
    m.opt.tolerance = opts.tolerance
    island = int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    m.opt.disableflags = (m.opt.disableflags & ~island) | (0 if opts.islands else island)
    return m


def solver_iterations(s, opts: PhysicsOptions, seconds: float = 1.5, skip_s: float = 0.5) -> tuple[float, int]:
    """(mean, max) constraint-solver iterations per physics step in the closed loop (hover)."""
    from deltaquad.sim.controller import attach, load_controller
    from deltaquad.sim.plant import build_plant
    from deltaquad.sim.port import STREAMS

    plant = build_plant(s, model_for(s, opts))
    attach(plant.sim, load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller))
    ticks, skip = int(round(seconds / opts.timestep)), int(round(skip_s / opts.timestep))
    plant.sim.reserve_logs(ticks)
    plant.sim.reset(plant.hover_omega)
    it = np.zeros(ticks, int)
    for k in range(ticks):
        plant.sim.run(1)
        it[k] = int(plant.data.solver_niter[0])
    for i in range(len(STREAMS)):
        plant.sim.take(i)
    return float(it[skip:].mean()), int(it[skip:].max())


def cost(s, opts: PhysicsOptions) -> dict:
    """One closed-loop run and one bare stepping run (the hover keyframe held by gravity's generalized
    forces, deltaquad.sim.plant.bare_hover_data; from C++)."""
    ticks = int(round(s.sim_duration / opts.timestep))
    t0 = time.process_time()
    m = run_scenario(s, None, profile=True, model=model_for(s, opts))
    cpu = time.process_time() - t0
    bare = model_for(s, opts)
    d = bare_hover_data(s, bare)
    t0 = time.thread_time()
    _plant.bare_step(bare, d, ticks)
    t_bare = time.thread_time() - t0
    if not abs(d.qpos[2] - s.initial.position[2]) < 0.5:
        raise RuntimeError(f"bare model left hover (z = {d.qpos[2]:.3f} m): its cost would include floor contacts")
    return {"rtf_loop": s.sim_duration / cpu, "us_mujoco_per_step_in_loop": 1e6 * m["profile"]["seconds_mujoco"] / ticks,
            "us_bare_per_step": 1e6 * t_bare / ticks, "us_bare_per_sim_ms": 1e3 * t_bare / s.sim_duration,
            "termination": m["termination"], "max_position_error_m": m["max_position_error_m"],
            "rms_attitude_error_deg": m["rms_attitude_error_deg"]}


CH6_FIGURES = ("peak_excited_axis_error_deg", "rms_excited_axis_error_deg", "peak_tau_m_mNm", "max_position_drift_mm",
               "max_ee_world_error_mm")


def ch6_check(keys: list[str]) -> dict:
    """Thesis 6.1 runs (deltaquad.studies.stabilisation) flown on the default plant
    (``physics.timestep = PLANT_TIMESTEP``: the runs' own files pin the 1 kHz plant, so the
    default is set explicitly) and on the 1 kHz fine plant (``physics.timestep = 0.001``):
    their peak figures side by side."""
    import tempfile

    from deltaquad.sim.params import PLANT_TIMESTEP
    from deltaquad.studies.stabilisation import metrics as M
    from deltaquad.studies.stabilisation import runs as SR

    by_key = {r.key: r for r in SR.RUNS}
    out = {}
    for k in keys:
        res = {}
        for label, ov in (("default", (f"physics.timestep={PLANT_TIMESTEP!r}",)),
                          ("fine 1 ms", ("physics.timestep=0.001",))):
            with tempfile.TemporaryDirectory() as d:
                m = run_scenario(SR.scenario(by_key[k], overrides=ov), Path(d) / "run")
                res[label] = {"termination": m["termination"], **{f: M.run_metrics(by_key[k], Path(d) / "run")[f]
                                                                  for f in CH6_FIGURES}}
        out[k] = res
        print(f"ch6 {k}: " + "; ".join(f"{f} {res['default'][f]:.4g} vs {res['fine 1 ms'][f]:.4g} "
                                       f"({100 * (res['default'][f] / res['fine 1 ms'][f] - 1):+.1f} %)"
                                       for f in CH6_FIGURES), flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="closed-loop hover [s] (after its settle)")
    ap.add_argument("--repeat", type=int, default=2, help="closed-loop repeats (best kept: shared machine)")
    ap.add_argument("--ch6", nargs="*", default=[], metavar="KEY",
                    help="also fly these thesis 6.1 runs (e.g. 6.5/ctf_l1) on the default and the fine plant")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    ch6 = ch6_check(a.ch6) if a.ch6 else {}
    truth = R.truth_runs()
    res = {}
    for name, opts in R.CASES.items():
        s = scenario_for(opts, a.duration)
        res[name] = {"options": {k: getattr(opts, k) for k in ("delta_model", "timestep", "integrator", "solver",
                                                              "iterations", "tolerance", "islands")},
                     "accuracy": R.accuracy(opts, truth), "solver_iterations": solver_iterations(s, opts)}
    for _ in range(a.repeat):
        for name, opts in R.CASES.items():
            r = cost(scenario_for(opts, a.duration), opts)
            best = res[name].get("cost")
            if best is None or r["rtf_loop"] > best["rtf_loop"]:
                if best is not None:
                    r["us_bare_per_sim_ms"] = min(r["us_bare_per_sim_ms"], best["us_bare_per_sim_ms"])
                res[name]["cost"] = r
            else:
                best["us_bare_per_sim_ms"] = min(best["us_bare_per_sim_ms"], r["us_bare_per_sim_ms"])
    base = res[BASELINE]["cost"]
    load1 = os.getloadavg()
    print(f"plant representation and options: accuracy on the stand vs the fine-step truth ({R.TRUTH.delta_model}, "
          f"{R.TRUTH.timestep * 1e6:g} us); cost in the hover scene (closed loop: {a.duration:g} s + settle, ctf_l1, "
          f"every model on, no log); ratios vs '{BASELINE}'; load average {load0[0]:.2f} -> {load1[0]:.2f} (2 cores)")
    print(f"| case | thesis move torque / force RMS % | Lissajous torque / force RMS % | loop gap mm | "
          f"within {R.LIMIT_PCT:g} % | bare MuJoCo CPU us per sim ms | x speed | closed loop x real time (CPU) | x speed | "
          "solver it/step | hover |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, r in res.items():
        acc, c = r["accuracy"], r["cost"]
        tm, li = acc["thesis_move"], acc["lissajous_2hz"]
        gap = max(tm["loop_gap_mm"], li["loop_gap_mm"])
        print(f"| {name} | {tm['torque_rms_pct']:.3f} / {tm['force_rms_pct']:.3f} | {li['torque_rms_pct']:.3f} / "
              f"{li['force_rms_pct']:.3f} | {gap:.4f} | {'yes' if R.within_limit(acc) else 'no'} | "
              f"{c['us_bare_per_sim_ms']:.2f} | {base['us_bare_per_sim_ms'] / c['us_bare_per_sim_ms']:.2f} | "
              f"{c['rtf_loop']:.1f} | {c['rtf_loop'] / base['rtf_loop']:.2f} | "
              f"{r['solver_iterations'][0]:.2f} / {r['solver_iterations'][1]} | {c['termination']}, "
              f"{1e3 * c['max_position_error_m']:.1f} mm, {c['rms_attitude_error_deg']:.3f} deg rms |")
    # the choice: representation x step at the default solver settings (the solver variants
    # take the same one Newton iteration per step, so their cost differs by noise only)
    solver = {k: getattr(R.PLANT, k) for k in ("integrator", "solver", "iterations", "tolerance", "islands")}
    ok = [n for n, r in res.items() if R.within_limit(r["accuracy"])
          and all(r["options"][k] == v for k, v in solver.items())]
    fastest = min(ok, key=lambda n: res[n]["cost"]["us_bare_per_sim_ms"]) if ok else None
    print(f"fastest representation and step within {R.LIMIT_PCT:g} % (bare MuJoCo per simulated ms, default "
          f"solver): {fastest}")
    if a.json:
        Path(a.json).write_text(json.dumps({"load_before": load0, "load_after": load1, "cases": res,
                                            "fastest_within_limit": fastest, "ch6": ch6}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
