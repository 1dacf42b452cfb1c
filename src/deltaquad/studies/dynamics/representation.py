"""Accuracy of the Delta's representation and integration settings in the MuJoCo plant
(docs/simulator.md, "Representation and step"): the arm's reaction wrench on the airframe
on the validation stand against the fine-step truth.

Truth: :data:`TRUTH`, the parallelograms as built (``pairs``, two rods each, the platform
free to rotate and held level by them) at a 10 µs step. A case runs the same stand moves
(:data:`deltaquad.studies.dynamics.validation.MOVES`: the thesis move and the 2 Hz
Lissajous, level) with its options; both are compared on the case's own step grid (the
truth recorded every 1 ms, every ``k``-th sample for a ``k`` ms step). The figure is the
reaction the airframe feels: the torque about its centre of mass, τ_B = τ_D + r_BD × f_D
(``QuadParams.delta_mount_B``; D's axes are B's), and the force, as RMS % of the truth
(:func:`deltaquad.studies.dynamics.validation.errors`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from deltaquad.sim.params import PLANT_TIMESTEP, PhysicsOptions
from deltaquad.vehicle import QuadParams

from . import validation as V

#: The fine-step truth: the parallelograms as built, 10 µs.
TRUTH = PhysicsOptions(timestep=1e-5, delta_model="pairs")
#: The plant's default (the scenario's ``physics`` defaults): one rod per parallelogram, 2 ms.
PLANT = PhysicsOptions(timestep=PLANT_TIMESTEP, delta_model="rods")
#: RMS limit of the reaction torque against the truth [%].
LIMIT_PCT = 2.0
_GRID = 1e-3  # s: the truth's record interval (the coarsest common grid of the cases' steps)

#: The cases of the study: representation x step x solver/integrator.
CASES: dict[str, PhysicsOptions] = {
    "pairs, 1 ms": replace(PLANT, timestep=1e-3, delta_model="pairs"),
    "rods, 1 ms": replace(PLANT, timestep=1e-3),
    "lumped, 1 ms": replace(PLANT, timestep=1e-3, delta_model="lumped"),
    "pairs, 2 ms": replace(PLANT, delta_model="pairs"),
    "rods, 2 ms (default)": PLANT,
    "lumped, 2 ms": replace(PLANT, delta_model="lumped"),
    "rods, 2 ms, islands on": replace(PLANT, islands=True),
    "rods, 2 ms, Newton 1 it": replace(PLANT, iterations=1),
    "rods, 2 ms, Newton tol 1e-6": replace(PLANT, tolerance=1e-6),
    "rods, 2 ms, CG": replace(PLANT, solver="CG"),
    "rods, 2 ms, PGS": replace(PLANT, solver="PGS"),
    "rods, 1 ms, implicitfast": replace(PLANT, timestep=1e-3, integrator="implicitfast"),
    "rods, 2 ms, implicitfast": replace(PLANT, integrator="implicitfast"),
}


def reaction_B(run) -> tuple[np.ndarray, np.ndarray]:
    """(torque about the airframe's CoM, force) of the arm on the airframe, (N, 3) each,
    B axes, from a stand run (frame D, level)."""
    r_BD = np.asarray(QuadParams().delta_mount_B, float)
    return run.torque_D + np.cross(r_BD, run.force_D), run.force_D


def _record_every(opts: PhysicsOptions) -> int:
    return max(1, int(round(_GRID / opts.timestep)))


def _stride(opts: PhysicsOptions) -> int:
    k = opts.timestep / _GRID
    if k > 1 and abs(k - round(k)) > 1e-9:
        raise ValueError(f"timestep = {opts.timestep:g} s is invalid here: must be 1 ms x an integer, or divide 1 ms")
    return max(1, int(round(k)))


def stand_run(opts: PhysicsOptions, move: str, g=None, m=None):
    """One validation move on the stand with ``opts``, recorded on the 1 ms grid (or the step's)."""
    import deltaquad as dq

    g, m = g or dq.DeltaGeometry(), m or dq.DeltaInertia()
    return V.delta_case(g, m, move, options=opts, record_every=_record_every(opts))["run"]


def truth_runs(g=None, m=None) -> dict:
    """The :data:`TRUTH` runs of every validation move (a few seconds each)."""
    return {mv: stand_run(TRUTH, mv, g, m) for mv in V.MOVES}


def accuracy(opts: PhysicsOptions, truth: dict, g=None, m=None) -> dict:
    """Per move: reaction torque (about the CoM) and force RMS % of the truth, the largest
    loop-closure gap [mm], and the wall time per stand step [µs]."""
    out = {}
    for mv, ref in truth.items():
        run = stand_run(opts, mv, g, m)
        k = _stride(opts)
        tr, fr = (x[::k] for x in reaction_B(ref))
        tc, fc = reaction_B(run)
        n = min(len(tr), len(tc))
        if abs(ref.t[::k][n - 1] - run.t[n - 1]) > 1e-9:
            raise RuntimeError(f"{mv}: the case's samples are not on the truth's grid")
        out[mv] = {"torque_rms_pct": V.errors(tc[:n], tr[:n])[0], "force_rms_pct": V.errors(fc[:n], fr[:n])[0],
                   "loop_gap_mm": 1e3 * float(run.loop_violation.max()), "stand_step_us": 1e6 * run.step_seconds}
    return out


def within_limit(acc: dict) -> bool:
    """Every move's reaction torque within :data:`LIMIT_PCT` RMS of the truth."""
    return all(a["torque_rms_pct"] < LIMIT_PCT for a in acc.values())


__all__ = ["TRUTH", "PLANT", "LIMIT_PCT", "CASES", "reaction_B", "stand_run", "truth_runs", "accuracy",
           "within_limit"]
