import numpy as np
import pytest

import deltaquad as dq
from deltaquad.params import describe


def test_reference_vehicle_figures():
    q = dq.QuadParams()
    # 2.4 kgf total maximum thrust (thesis 2.1), thrust-to-weight ~2.2 at 1.1 kg.
    assert q.max_thrust / dq.vehicle.G0 == pytest.approx(2.4, rel=0.01)
    assert q.max_thrust / (1.10 * dq.vehicle.G0) == pytest.approx(2.2, abs=0.05)
    for r in describe(q):
        assert r["unit"] and r["source"]


def test_rotor_layout_matches_thesis_mixer():
    """Rows of the thesis' mixer A (3.1.4) from the layout: roll = sum y_i k_F,
    pitch = -sum x_i k_F, yaw = -spin_i k_Q."""
    q = dq.QuadParams()
    pos = q.rotor_positions()
    s = q.arm_length / np.sqrt(2)
    np.testing.assert_allclose(pos[:, 1] / s, [-1, -1, 1, 1])   # roll row: -,-,+,+
    np.testing.assert_allclose(-pos[:, 0] / s, [-1, 1, 1, -1])  # pitch row: -,+,+,-
    np.testing.assert_allclose(-q.rotor_spins(), [-1, 1, -1, 1])  # yaw row: -kQ, kQ, -kQ, kQ
    np.testing.assert_allclose(np.linalg.norm(pos, axis=1), q.arm_length)


@pytest.mark.parametrize("kw, pat", [
    ({"mass": 0.0}, r"QuadParams\.mass = 0\.0 is invalid: must be > 0"),
    ({"inertia": (1e-3, 1e-3, 5e-3)}, r"QuadParams\.inertia .* physical tensor"),
    ({"omega_min": 2000.0}, r"omega_min = 2000\.0 is invalid"),
    ({"delta_mount_B": (0, 0, float("nan"))}, r"delta_mount_B .* finite"),
])
def test_bad_vehicle_rejected(kw, pat):
    with pytest.raises(ValueError, match=pat):
        dq.QuadParams(**kw)
