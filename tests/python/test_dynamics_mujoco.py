"""The analytic models (core) against MuJoCo on the stand (docs/dynamics.md).

Truth: the wrench MuJoCo's force/torque sensors read between the stand and the arm's
base while the servos drive the arm; the models are evaluated at MuJoCo's own motion.
Figures are in percent of the truth (RMS and peak); the numbers quoted in
docs/dynamics.md come from deltaquad.studies.dynamics.report with the same functions.
"""
from __future__ import annotations

import numpy as np
import pytest

import deltaquad as dq
from deltaquad import sim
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


def test_production_step_matches_10us_reference():
    """Production options vs the same move at a 10 us step: wrench within 2 % RMS."""
    for move in V.MOVES:
        prod = V.delta_case(G, M, move)["run"]
        ref = V.delta_case(G, M, move, options=sim.PhysicsOptions(timestep=1e-5), record_every=100)["run"]
        n = min(len(prod.t), len(ref.t))
        np.testing.assert_allclose(prod.t[:n], ref.t[:n], atol=1e-9)
        for key in ("torque_D", "force_D"):
            rms, _ = V.errors(getattr(prod, key)[:n], getattr(ref, key)[:n])
            assert rms < 2.0, (move, key, rms)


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
