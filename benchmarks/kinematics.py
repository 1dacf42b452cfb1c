"""Delta kinematics throughput: the core's batched IK, FK and Jacobian against a
vectorised numpy implementation of the same formulas (written here), on 1e6
points, printed as ratios; plus the per-call time of a scalar call from Python.

    .venv/bin/python benchmarks/kinematics.py [--n 1000000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import deltaquad as dq
from deltaquad import delta

PHI = np.array(delta.ARM_AZIMUTH)
C, S = np.cos(PHI), np.sin(PHI)


def np_ik(g, p):
    x = p[:, 0:1] * C + p[:, 1:2] * S  # (N, 3) arm-frame coordinates
    y = -p[:, 0:1] * S + p[:, 1:2] * C
    z = p[:, 2:3]
    L, l = g.upper_arm, g.lower_arm
    u = x + g.platform_radius - g.base_radius
    E = -2 * u * L
    F = 2 * z * L
    G = u * u + y * y + z * z + L * L - l * l
    sq = np.sqrt(E * E + F * F - G * G)
    # knee-out root of the tangent half-angle quadratic, cancellation-free form
    t = np.where(F < 0, (G + E) / (sq - F), -(F + sq) / (G - E))
    th = 2 * np.arctan(t)
    smax = l * math.sin(g.passive_max)
    bad = (th < g.theta_min) | (th > g.theta_max) | (np.abs(y) > smax)
    return np.where(bad.any(axis=1, keepdims=True), np.nan, th)


def np_centres(g, th):
    rad = g.base_radius - g.platform_radius + g.upper_arm * np.cos(th)
    return np.stack([rad * C, rad * S, -g.upper_arm * np.sin(th)], axis=-1)  # (N, 3 arms, 3)


def np_limits_ok(g, th, p):
    y = -p[:, 0:1] * S + p[:, 1:2] * C
    ok = (th >= g.theta_min) & (th <= g.theta_max) & (np.abs(y) <= g.lower_arm * math.sin(g.passive_max))
    return ok.all(axis=1)


def np_fk(g, th, check_limits=True):
    c = np_centres(g, th)
    d12 = c[:, 1] - c[:, 0]
    d = np.linalg.norm(d12, axis=1)
    ex = d12 / d[:, None]
    a13 = c[:, 2] - c[:, 0]
    i = np.einsum("ij,ij->i", ex, a13)
    eyv = a13 - i[:, None] * ex
    j = np.linalg.norm(eyv, axis=1)
    ey = eyv / j[:, None]
    ez = np.cross(ex, ey)
    ez *= np.where(ez[:, 2:3] > 0, -1.0, 1.0)
    x = d / 2
    y = (i * i + j * j - 2 * i * x) / (2 * j)
    z = np.sqrt(g.lower_arm**2 - x * x - y * y)
    p = c[:, 0] + x[:, None] * ex + y[:, None] * ey + z[:, None] * ez
    if check_limits:
        p[~np_limits_ok(g, th, p)] = np.nan
    return p


def np_jacobian(g, th):
    p = np_fk(g, th, check_limits=False)
    ct, st = np.cos(th), np.sin(th)
    rad = g.platform_radius - g.base_radius - g.upper_arm * ct
    s = p[:, None, :] + np.stack([rad * C, rad * S, g.upper_arm * st], axis=-1)  # link vectors (N, 3, 3)
    e = np.stack([-g.upper_arm * st * C, -g.upper_arm * st * S, -g.upper_arm * ct], axis=-1)
    jq = np.einsum("nij,nij->ni", s, e)
    return np.linalg.solve(s, jq[:, :, None] * np.eye(3)[None])


def best_of(fn, repeat):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    g = dq.DeltaGeometry()
    rng = np.random.default_rng(0)
    p = rng.uniform([-0.09, -0.09, -0.23], [0.09, 0.09, -0.16], size=(args.n, 3))
    p = p[delta.reachability(g, p) == 0]
    th = delta.inverse_kinematics(g, p)
    n = len(p)
    print(f"deltaquad kinematics benchmark: {n} reachable points, best of {args.repeat}")
    print(f"{'operation':<10} {'core [Mpts/s]':>14} {'numpy [Mpts/s]':>15} {'core/numpy':>11}  max |diff|")
    cases = [
        ("IK", lambda: delta.inverse_kinematics(g, p), lambda: np_ik(g, p)),
        ("FK", lambda: delta.forward_kinematics(g, th), lambda: np_fk(g, th)),
        ("Jacobian", lambda: delta.jacobian(g, th), lambda: np_jacobian(g, th)),
    ]
    for name, core_fn, np_fn in cases:
        tc, rc = best_of(core_fn, args.repeat)
        tn, rn = best_of(np_fn, args.repeat)
        print(f"{name:<10} {n / tc / 1e6:14.2f} {n / tn / 1e6:15.2f} {tn / tc:10.1f}x  {np.abs(rc - rn).max():.1e}")
    # Scalar call from Python, through the public API.
    p1 = p[0].copy()
    t1 = th[0].copy()
    for name, fn in (("IK", lambda: delta.inverse_kinematics(g, p1)), ("FK", lambda: delta.forward_kinematics(g, t1)),
                     ("Jacobian", lambda: delta.jacobian(g, t1))):
        for _ in range(2000):
            fn()
        k = 100_000
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            for _ in range(k):
                fn()
            best = min(best, (time.perf_counter() - t0) / k)
        print(f"scalar {name:<9} {best * 1e6:6.2f} us per call")


if __name__ == "__main__":
    main()
