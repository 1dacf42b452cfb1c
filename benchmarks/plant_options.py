"""Plant physics options: cost against accuracy, side by side, in one run.

For each set of MuJoCo options (solver, iterations, tolerance, integrator; the 1 ms step
is kept, DESIGN.md asks physics at 1 kHz or finer):

- accuracy: the arm's reaction on the airframe (torque_D, force_D at the Delta base) on
  the validation stand (deltaquad.studies.dynamics.validation: the thesis move and the 2 Hz
  Lissajous, level) against the fine-step truth (10 us step, default options), RMS % of
  the truth, and the loop-closure gap;
- cost: the full closed loop (hover, every model on, ctf_l1 in the C++ port, no log)
  with the scene's options set to the same values, real-time factor and MuJoCo's time
  per tick inside the loop, and bare mj_step of the same model from C++;
  ratios against the default options measured in the same run (the cases interleaved,
  round after round, the best round of each kept);
- the constraint solver's iterations per physics step in the closed loop (mean/max, a
  count: the same on a busy machine), which bounds what a solver option can save.

Only physics options change: the model's representation is the builder's.

    .venv/bin/python benchmarks/plant_options.py [--duration 10] [--repeat 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parents[1]

import deltaquad as dq  # noqa: E402
from deltaquad import _plant  # noqa: E402
from deltaquad.studies.dynamics import validation as V  # noqa: E402
from deltaquad.sim.params import PhysicsOptions  # noqa: E402
from deltaquad.sim.plant import build_model  # noqa: E402
from deltaquad.sim.runner import run_scenario  # noqa: E402
from deltaquad.sim.scenario import load_scenario  # noqa: E402

DEFAULT = PhysicsOptions()
CASES = {
    "default: Newton, 20 it, tol 1e-10": DEFAULT,
    "Newton, tol 1e-8": replace(DEFAULT, tolerance=1e-8),
    "Newton, tol 1e-6": replace(DEFAULT, tolerance=1e-6),
    "Newton, 3 it": replace(DEFAULT, iterations=3),
    "Newton, 1 it": replace(DEFAULT, iterations=1),
    "CG, 20 it, tol 1e-10": replace(DEFAULT, solver="CG"),
    "CG, tol 1e-6": replace(DEFAULT, solver="CG", tolerance=1e-6),
    "PGS, 20 it, tol 1e-10": replace(DEFAULT, solver="PGS"),
    "implicitfast (Newton)": replace(DEFAULT, integrator="implicitfast"),
}
_SOLVER = {"Newton": mujoco.mjtSolver.mjSOL_NEWTON, "CG": mujoco.mjtSolver.mjSOL_CG,
           "PGS": mujoco.mjtSolver.mjSOL_PGS}
_INTEGRATOR = {"Euler": mujoco.mjtIntegrator.mjINT_EULER, "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT}


def accuracy(opts: PhysicsOptions, truth: dict) -> dict:
    g, m = dq.DeltaGeometry(), dq.DeltaInertia()
    out = {}
    for move in V.MOVES:
        run = V.delta_case(g, m, move, options=opts)["run"]
        ref = truth[move]
        n = min(len(run.t), len(ref.t))
        out[move] = {"torque_rms_pct": V.errors(run.torque_D[:n], ref.torque_D[:n])[0],
                     "force_rms_pct": V.errors(run.force_D[:n], ref.force_D[:n])[0],
                     "loop_gap_mm": 1e3 * float(run.loop_violation.max())}
    return out


def _set(model: mujoco.MjModel, opts: PhysicsOptions) -> None:
    model.opt.solver = _SOLVER[opts.solver]
    model.opt.iterations = opts.iterations
    model.opt.tolerance = opts.tolerance
    model.opt.integrator = _INTEGRATOR[opts.integrator]


def solver_iterations(s, opts: PhysicsOptions, ticks: int = 1500, skip: int = 500) -> tuple[float, int]:
    """(mean, max) constraint-solver iterations per physics step in the closed loop
    (hover; the first ``skip`` ticks left out): what a solver option can save."""
    import numpy as np

    from deltaquad.sim.controller import attach, load_controller
    from deltaquad.sim.plant import STREAMS, build_plant

    plant = build_plant(s)
    _set(plant.model, opts)
    attach(plant.sim, load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller))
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
    """One closed-loop run and one bare stepping run with ``opts``."""
    ticks = int(round(s.duration / s.physics.timestep))
    model = build_model(s)
    _set(model, opts)
    t0 = time.perf_counter()
    m = run_scenario(s, None, profile=True, model=model)
    wall = time.perf_counter() - t0
    bare = build_model(s)
    _set(bare, opts)
    d = mujoco.MjData(bare)
    key = mujoco.mj_name2id(bare, mujoco.mjtObj.mjOBJ_KEY, "hover")
    mujoco.mj_resetDataKeyframe(bare, d, key)
    d.qpos[0:3] = s.initial.position
    t0 = time.perf_counter()
    _plant.bare_step(bare, d, ticks)
    t_bare = time.perf_counter() - t0
    r = {"rtf_loop": s.duration / wall, "us_mujoco_in_loop": 1e6 * m["profile"]["seconds_mujoco"] / ticks,
         "us_bare_step": 1e6 * t_bare / ticks, "termination": m["termination"],
         "max_position_error_m": m["max_position_error_m"], "max_attitude_error_deg": m["max_attitude_error_deg"]}
    return r


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="closed-loop hover [s]")
    ap.add_argument("--repeat", type=int, default=2, help="closed-loop repeats (best kept: shared machine)")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    g, m = dq.DeltaGeometry(), dq.DeltaInertia()
    truth = {mv: V.delta_case(g, m, mv, options=PhysicsOptions(timestep=1e-5), record_every=100)["run"]
             for mv in V.MOVES}
    s = load_scenario(ROOT / "scenarios" / "hover.toml", ["controller.kind=ctf_l1", f"duration={a.duration}"])
    res = {name: {"accuracy": accuracy(opts, truth), "solver_iterations": solver_iterations(s, opts)}
           for name, opts in CASES.items()}
    # cost: the cases interleaved, round after round, the best round kept per case (a shared
    # machine's load changes by the minute; interleaving spreads it over every case)
    for _ in range(a.repeat):
        for name, opts in CASES.items():
            r = cost(s, opts)
            if "cost" not in res[name] or r["rtf_loop"] > res[name]["cost"]["rtf_loop"]:
                res[name]["cost"] = r
            res[name]["cost"]["us_bare_step"] = min(res[name]["cost"]["us_bare_step"], r["us_bare_step"])
    base = res[next(iter(CASES))]["cost"]
    load1 = os.getloadavg()
    print(f"plant options: 1 ms step; accuracy on the stand vs the 10 us truth; cost in the closed loop (hover "
          f"{a.duration:g} s, ctf_l1, every model on, no log); load average {load0[0]:.2f} -> {load1[0]:.2f}")
    print(f"{'options':34s} {'thesis move':>17s} {'Lissajous 2 Hz':>17s} {'loop gap':>9s} | {'RTF':>6s} "
          f"{'x dflt':>6s} {'MuJoCo us':>9s} {'bare us':>8s} {'x dflt':>6s} {'iter/step':>9s}")
    print(f"{'':34s} {'torque/force RMS%':>17s} {'torque/force RMS%':>17s} {'mm':>9s} |")
    for name, r in res.items():
        acc, c = r["accuracy"], r["cost"]
        tm, li = acc["thesis_move"], acc["lissajous_2hz"]
        gap = max(tm["loop_gap_mm"], li["loop_gap_mm"])
        print(f"{name:34s} {tm['torque_rms_pct']:8.3f}/{tm['force_rms_pct']:<8.3f} "
              f"{li['torque_rms_pct']:8.3f}/{li['force_rms_pct']:<8.3f} {gap:9.4f} | {c['rtf_loop']:6.1f} "
              f"{c['rtf_loop'] / base['rtf_loop']:6.2f} {c['us_mujoco_in_loop']:9.2f} {c['us_bare_step']:8.2f} "
              f"{base['us_bare_step'] / c['us_bare_step']:6.2f} {r['solver_iterations'][0]:5.2f}/{r['solver_iterations'][1]:<3d} "
              f"{c['termination']}, hover max position error "
              f"{1e3 * c['max_position_error_m']:.2f} mm")
    if a.json:
        Path(a.json).write_text(json.dumps({"load_before": load0, "load_after": load1, "cases": res}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
