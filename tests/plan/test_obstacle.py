"""Obstacles: signed distance against brute force, gradients against finite differences."""

import numpy as np
import pytest

from deltaquad.plan.obstacle import Box, SineCurve, distance_and_gradient


def _brute_sine(curve, p):
    u = np.linspace(p[0] - 30, p[0] + 30, 600001)
    return np.min(np.hypot(u - p[0], curve.height(u) - p[1]))


def test_sine_distance_matches_brute_force():
    curve = SineCurve()
    rng = np.random.default_rng(11)
    pts = np.column_stack([rng.uniform(-15, 5, 40), rng.uniform(-4, 14, 40)])
    d = curve.signed_distance(pts)
    for p, di in zip(pts, d):
        ref = _brute_sine(curve, p)
        assert abs(abs(di) - ref) < 1e-6
        assert np.sign(di) == np.sign(curve.height(p[0]) - p[1])  # free side below


def test_sine_known_points():
    curve = SineCurve()
    # Directly below the lobe tip (x = -3π/2·... the minimum at x = -4.712, f = 1): d = 1 - y.
    x_tip = -1.5 * np.pi
    np.testing.assert_allclose(curve.signed_distance([x_tip, 0.25]), [0.75], atol=1e-9)
    assert curve.signed_distance([0.0, 7.0])[0] < 0  # above the wave: inside
    flipped = SineCurve(free_side="above")
    np.testing.assert_allclose(flipped.signed_distance([x_tip, 0.25]), [-0.75], atol=1e-9)


@pytest.mark.parametrize("shape", [SineCurve(), Box(center=[1.0, 2.0, 0.5], half=[0.4, 1.0, 0.2]),
                                   Box(center=[0.0, 0.0], half=[1.0, 0.5])])
def test_gradient_matches_central_differences(shape):
    rng = np.random.default_rng(5)
    dim = shape.dim
    h = 1e-6
    checked = 0
    for p in rng.uniform(-3, 3, size=(60, dim)) + (np.array([0.0, 2.0]) if dim == 2 else 0):
        if isinstance(shape, SineCurve) and not 0.05 < shape.signed_distance(p)[0] < 1.5:
            continue  # smooth region used by the planner (inside the region of influence)
        g = shape.gradient(p)[0]
        fd = np.array([(shape.signed_distance(p + h * e)[0] - shape.signed_distance(p - h * e)[0]) / (2 * h)
                       for e in np.eye(dim)])
        if isinstance(shape, Box) and np.sort(np.abs(np.abs(p - shape.center) - shape.half))[0] < 1e-3:
            continue  # on a face/edge crease
        np.testing.assert_allclose(g, fd, atol=1e-5)
        d, g2 = distance_and_gradient(shape, p)
        np.testing.assert_allclose(g2[0], g)
        np.testing.assert_allclose(d, shape.signed_distance(p))
        checked += 1
    assert checked >= 5


def test_box_closed_form():
    box = Box(center=[0.0, 0.0, 0.0], half=[1.0, 2.0, 3.0])
    np.testing.assert_allclose(box.signed_distance([[2.0, 0, 0], [0, 0, 0], [2.0, 3.0, 0.0]]),
                               [1.0, -1.0, np.sqrt(2.0)])


def test_bad_obstacles_raise():
    with pytest.raises(ValueError, match="free_side"):
        SineCurve(free_side="left")
    with pytest.raises(ValueError, match="half extents"):
        Box(center=[0, 0], half=[1, 0])
    with pytest.raises(ValueError, match="shape"):
        SineCurve().signed_distance(np.zeros(3))
