"""Margins of the position loops designed for tracking (the pick-and-place mission's gains,
docs/missions.md "Tracking"): the sampled loop model's blocks are the attitude analysis'
own, and its delay margin is cross-checked by closing the loop through whole samples of delay."""
from __future__ import annotations

import math

import numpy as np
import pytest

from deltaquad.control import analysis as an
from deltaquad.control.gains import with_gains
from deltaquad.scenarios import find, read


@pytest.fixture(scope="module")
def mission_params():
    return with_gains(None, read(find("missions/pick_place"))["flight"]["controller"]["gains"])


@pytest.mark.parametrize("l1", [False, True])
def test_the_attitude_loop_inside_is_the_attitude_analysis_closed(mission_params, l1):
    """The closed attitude loop the x/y model runs is loop_discrete's loop closed (same
    eigenvalues, plus the translation's two integrators), and follows its command at DC."""
    A, B, _ = an._attitude_closed(mission_params, 0, l1, 9.81)
    loop = an.loop_discrete(mission_params, 0, l1=l1)
    M = loop.A + loop.B @ np.linalg.solve(np.eye(1) - loop.D, loop.C)
    ev = np.sort_complex(np.linalg.eigvals(A))
    ref = np.sort_complex(np.r_[np.linalg.eigvals(M), 1.0, 1.0])
    np.testing.assert_allclose(ev, ref, atol=1e-8)
    keep = [i for i in range(A.shape[0]) if i not in (3, 4)]  # without v, p
    x = np.linalg.solve(np.eye(len(keep)) - A[np.ix_(keep, keep)], B[keep])
    assert x[0, 0] == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("axis, gm_db, pm_deg, w_gc", [(0, 9.7, 49.0, 3.12), (1, 9.7, 49.0, 3.12),
                                                       (2, 12.3, 35.4, 13.02)])
def test_tracking_margins(mission_params, axis, gm_db, pm_deg, w_gc):
    """The figures of docs/missions.md; the loop closed through d samples of delay is stable
    below PM / w_gc and unstable above it."""
    m = an.position_margins(mission_params, axis, l1=True)
    assert m.gain_margin_db == pytest.approx(gm_db, abs=0.1)
    assert m.phase_margin_deg == pytest.approx(pm_deg, abs=0.3)
    assert m.w_gc == pytest.approx(w_gc, rel=0.01)
    loop = an.position_loop_discrete(mission_params, axis, l1=True)
    d = m.delay_margin / loop.Ts
    assert loop.closed_loop_radius(math.floor(d)) < 1.0 < loop.closed_loop_radius(math.ceil(d))


def test_the_mission_gains_track_faster_than_the_hover_tuning(mission_params):
    hover = [an.position_margins(None, ax) for ax in (0, 2)]
    mission = [an.position_margins(mission_params, ax) for ax in (0, 2)]
    for h, t in zip(hover, mission):
        assert t.w_gc > 2 * h.w_gc
        assert t.phase_margin_deg > 35.0 and t.gain_margin_db > 6.0
