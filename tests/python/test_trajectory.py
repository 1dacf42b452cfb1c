"""deltaquad.trajectory: the motion primitives against their closed forms, finite
differences and continuity at the segment ends; the sampled setpoint table against the
trajectory at the radio's send times."""

import math

import numpy as np
import pytest

from deltaquad.trajectory import Segment, Track, Trajectory, min_jerk, planned_segment


def test_min_jerk_matches_the_quintic_closed_form():
    rng = np.random.default_rng(3)
    p0, p1, T = rng.normal(size=3), rng.normal(size=3), 0.7
    t = np.sort(rng.uniform(0.0, T, 500))
    p, v, a = min_jerk(p0, p1, T, t)
    tau = (t / T)[:, None]
    d = p1 - p0
    np.testing.assert_allclose(p, p0 + d * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), atol=1e-14)
    np.testing.assert_allclose(v, d * (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T, atol=1e-13)
    np.testing.assert_allclose(a, d * (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2, atol=1e-12)


def test_min_jerk_derivatives_are_the_finite_differences():
    T, h = 0.5, 1e-6
    t = np.linspace(0.01, T - 0.01, 97)
    p, v, a = min_jerk([0.0, 0.08, -0.18], [0.0, 0.0, -0.18], T, t)
    pp, vp, _ = min_jerk([0.0, 0.08, -0.18], [0.0, 0.0, -0.18], T, t + h)
    pm, vm, _ = min_jerk([0.0, 0.08, -0.18], [0.0, 0.0, -0.18], T, t - h)
    np.testing.assert_allclose((pp - pm) / (2 * h), v, atol=1e-8)
    np.testing.assert_allclose((vp - vm) / (2 * h), a, atol=1e-6)


def test_min_jerk_is_exact_at_its_ends_and_peaks_where_it_must():
    d, T = 0.08, 0.5
    p, v, a = min_jerk([0.0], [d], T, [0.0, T, -1.0, T + 1.0])
    assert p[:, 0].tolist() == [0.0, d, 0.0, d]
    assert np.all(v == 0.0) and np.all(a == 0.0)
    t = np.linspace(0.0, T, 100001)
    p, v, a = min_jerk([0.0], [d], T, t)
    assert v.max() == pytest.approx(1.875 * d / T, rel=1e-9)          # at tau = 1/2
    assert a.max() == pytest.approx(10 / math.sqrt(3) * d / T**2, rel=1e-8)  # at tau = 1/2 - sqrt(3)/6


def test_a_track_is_continuous_in_p_v_a_at_every_segment_end():
    start = np.array([0.0, 0.08, -0.18])
    segs = (Segment(2.0, 0.6, "min_jerk", end=np.array([0.04, -0.04, -0.22])),
            Segment(2.6, 0.6, "min_jerk", end=np.array([-0.04, 0.03, -0.15])),
            Segment(3.2, 0.3, "hold"),
            Segment(3.5, 0.5, "min_jerk", end=np.array([0.0, 0.0, -0.18])))
    tr = Track(start, segs)
    eps = 1e-9
    for s in segs:
        for te in (s.t0, s.t1):
            lo, hi = tr.sample([te - eps]), tr.sample([te + eps])
            for x, y in zip(lo, hi):
                np.testing.assert_allclose(x, y, atol=1e-6)
    p, v, a = tr.sample([0.0, 2.6, 3.2, 3.35, 4.0, 9.0])
    np.testing.assert_allclose(p[0], start)
    np.testing.assert_allclose(p[1], segs[0].end, atol=1e-15)
    np.testing.assert_allclose(p[2], segs[1].end, atol=1e-15)
    np.testing.assert_allclose(p[3], segs[1].end)  # the hold
    np.testing.assert_allclose(p[4], p[5])
    assert np.all(v[[0, 1, 2, 3, 4, 5]] == 0.0) and np.all(a[[0, 2, 3, 5]] == 0.0)
    np.testing.assert_allclose(tr.final(), [0.0, 0.0, -0.18])


def test_linear_and_planned_segments():
    tr = Track(np.zeros(1), (Segment(1.0, 2.0, "linear", end=np.array([4.0])),))
    p, v, a = tr.sample([0.5, 1.0, 2.0, 3.0, 3.5])
    np.testing.assert_allclose(p[:, 0], [0.0, 0.0, 2.0, 4.0, 4.0])
    np.testing.assert_allclose(v[:, 0], [0.0, 2.0, 2.0, 2.0, 0.0])
    assert np.all(a == 0.0)
    ts = np.arange(0.0, 1.0001, 0.01)
    seg = planned_segment(0.5, ts, np.sin(ts)[:, None], np.cos(ts)[:, None], -np.sin(ts)[:, None])
    tr = Track(np.zeros(1), (seg,))
    p, v, a = tr.sample(ts + 0.5)
    np.testing.assert_allclose(p[:, 0], np.sin(ts), atol=1e-15)   # exact at its samples
    np.testing.assert_allclose(v[:, 0], np.cos(ts), atol=1e-15)
    np.testing.assert_allclose(a[:, 0], -np.sin(ts), atol=1e-15)
    with pytest.raises(ValueError, match="increasing"):
        planned_segment(0.0, [0.0, 0.0], np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)))


def test_the_sampled_table_is_the_trajectory_at_every_radio_send():
    """The plant interpolates its setpoint table linearly; sampled at the radio period, the
    table gives the trajectory itself at every send tick (every 10 ms of sim time)."""
    from deltaquad.sim.reference import setpoint_table

    arm = Track(np.array([0.0, 0.08, -0.18]), (Segment(2.0, 0.5, "min_jerk", end=np.array([0.0, 0.0, -0.18])),))
    pos = Track(np.array([0.0, 0.0, 1.0]), (Segment(0.3, 1.0, "min_jerk", end=np.array([0.5, -0.2, 1.3])),))
    yaw = Track(np.zeros(1), (Segment(1.0, 0.7, "min_jerk", end=np.array([0.4])),))
    traj = Trajectory(pos, yaw, arm, "platform", settle=1.5)
    tab = setpoint_table(traj, "delta", 0.01, 3.0)
    t_sim = np.arange(0, 451) * 0.01
    ref = traj.sample(t_sim - 1.5)
    at = lambda cols: np.column_stack([np.interp(t_sim, tab[:, 0], tab[:, c]) for c in cols])  # noqa: E731
    np.testing.assert_allclose(at((1, 2, 3)), ref["position"], atol=1e-12)
    np.testing.assert_allclose(at((4, 5, 6)), ref["velocity"], atol=1e-12)
    np.testing.assert_allclose(at((7,))[:, 0], ref["yaw"], atol=1e-12)
    np.testing.assert_allclose(at((8, 9, 10)), ref["arm"], atol=1e-12)
    np.testing.assert_allclose(at((11, 12, 13)), ref["acceleration"], atol=1e-12)
    assert tab[0, 0] == 0.0 and tab[-1, 0] == pytest.approx(1.5 + 2.5)
