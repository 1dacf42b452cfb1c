"""The analytic models (core) against MuJoCo on the stand (docs/dynamics.md).

Truth: the wrench MuJoCo's force/torque sensors read between the stand and the arm's
base while the servos drive the arm; the models are evaluated at MuJoCo's own motion.
Figures are in percent of the truth (RMS and peak); the numbers quoted in
docs/dynamics.md come from deltaquad.studies.dynamics.report with the same functions.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import deltaquad as dq
from deltaquad import sim
from deltaquad.studies.dynamics import representation as R
from deltaquad.studies.dynamics import validation as V

G, M, S = dq.DeltaGeometry(), dq.DeltaInertia(), dq.SerialArm()
TILTS = {"level": (0.0, 0.0), "tilted_20_10": (20.0, 10.0)}


@pytest.fixture(scope="module")
def delta_cases():
    return {(mv, t): V.delta_case(G, M, mv, gravity_D=V.tilt_gravity(*TILTS[t])) for mv in V.MOVES for t in TILTS}


@pytest.mark.parametrize("move", sorted(V.MOVES))
@pytest.mark.parametrize("tilt", sorted(TILTS))
def test_full_model_within_2_percent(delta_cases, move, tilt):
    c = delta_cases[(move, tilt)]
    for what in ("torque", "force", "tau"):
        rms, peak = c["full"][what]
        assert rms < 2.0 and peak < 3.0, (what, rms, peak)
    assert c["loop_violation_mm"] < 0.1


@pytest.mark.parametrize("move", sorted(V.MOVES))
def test_simplified_variants_are_measurably_worse(delta_cases, move):
    """The thesis' base torque (eq. 3.9 projection) is off by > 15 %; lumping alone by
    > 1 % (torque; the force of the lumped masses is exact)."""
    c = delta_cases[(move, "level")]
    assert c["thesis"]["torque"][0] > 15.0
    assert 1.0 < c["lumped"]["torque"][0] < 15.0
    assert c["lumped"]["force"][0] < 0.5


@pytest.fixture(scope="module")
def fine_truth():
    """The fine-step truth of docs/simulator.md: the parallelograms as built (pairs), 10 us."""
    return R.truth_runs(G, M)


def test_plant_reaction_within_2_percent_of_fine_truth(fine_truth):
    """The flight plant's representation and step (the scenario's physics defaults: one rod
    per parallelogram, platform on slides, 2 ms) keep the arm's reaction on the airframe
    (torque about its CoM, force) within 2 % RMS of the fine-step truth on both validation
    moves (measured 0.35 / 0.73 % torque); the lumped representation (no rod bodies) does
    not (3.3 / 5.5 %), so the bound separates the representations."""
    from deltaquad.sim.scenario import PhysicsSpec

    spec = PhysicsSpec()
    assert (spec.timestep, spec.delta_model, spec.integrator) == (R.PLANT.timestep, R.PLANT.delta_model,
                                                                  R.PLANT.integrator)
    acc = R.accuracy(R.PLANT, fine_truth, G, M)
    for move, a in acc.items():
        assert a["torque_rms_pct"] < R.LIMIT_PCT and a["force_rms_pct"] < R.LIMIT_PCT, (move, a)
        assert a["loop_gap_mm"] < 0.5, (move, a)
    assert acc["lissajous_2hz"]["torque_rms_pct"] > 0.1  # a real step error, not the truth compared with itself
    lumped = R.accuracy(dataclasses.replace(R.PLANT, delta_model="lumped"),
                        {"thesis_move": fine_truth["thesis_move"]}, G, M)
    assert lumped["thesis_move"]["torque_rms_pct"] > R.LIMIT_PCT


def test_one_rod_per_link_equals_the_rod_pairs():
    """One rod per parallelogram with the platform on slides moves and loads the base as the
    two-rod parallelograms do (docs/dynamics.md, section 2): at the same step the reaction
    torques agree to < 0.01 % RMS and the platform paths to < 1 um."""
    for move in V.MOVES:
        a = R.stand_run(dataclasses.replace(R.PLANT, delta_model="pairs"), move, G, M)
        b = R.stand_run(R.PLANT, move, G, M)
        assert V.errors(R.reaction_B(b)[0], R.reaction_B(a)[0])[0] < 0.01
        assert np.abs(a.p_D - b.p_D).max() < 1e-6


def test_power_balance_delta_and_serial():
    """sum tau_i thetadot_i (model torques, MuJoCo rates) = d(KE + PE)/dt of MuJoCo; the
    residual is the integrator's O(h) energy error (0.1 ms step here)."""
    opts = sim.PhysicsOptions(timestep=1e-4, energy=True)
    c = V.delta_case(G, M, "thesis_move", options=opts)
    pr = V.power_residual(c["run"], c["full"]["reaction"].tau)
    assert pr["model"] < 0.5 and pr["model_vs_servo"] < 0.5
    cs = V.serial_case(S, "thesis_move", options=opts)
    ps = V.power_residual(cs["run"], cs["tau_model"])
    assert ps["model"] < 0.5 and ps["model_vs_servo"] < 0.01


@pytest.mark.parametrize("move", sorted(V.SERIAL_MOVES))
@pytest.mark.parametrize("tilt", sorted(TILTS))
def test_serial_rnea_is_exact(move, tilt):
    c = V.serial_case(S, move, gravity_D=V.tilt_gravity(*TILTS[tilt]))
    # The RNEA is exact for this arm and the payload is a point mass in both
    # models: agreement to numerical precision (measured ~5e-10 % of the truth).
    for what in ("torque", "force", "tau"):
        rms, peak = c[what]
        assert rms < 1e-7 and peak < 1e-7, (what, rms, peak)
