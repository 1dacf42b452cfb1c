"""Derive the polynomial coefficients of core/src/float_math.cpp (the float kernels of
the flight step) by Lawson's iteratively reweighted least squares, which converges to the
minimax (equal-ripple) fit, and print them rounded to float with the fit's error.

  sin r = r + r^3 (S1 + S2 r^2 + S3 r^4)        |r| <= pi/4, relative error
  cos r = 1 - r^2/2 + r^4 (C1 + C2 r^2 + C3 r^4)  |r| <= pi/4, absolute error
  atan t = t + t^3 P(t^2), P of degree 8          0 <= t <= 1, relative error

tests/cpp/test_float_math.cpp checks the kernels built from them against the host's libm.
Run: .venv/bin/python firmware/tools/minimax.py
"""

from __future__ import annotations

import numpy as np


def lawson(powers: list[int], target, weight, x: np.ndarray, iters: int = 300) -> tuple[np.ndarray, float]:
    """Coefficients c of sum_k c_k x^powers[k] ~ target(x), minimising max |weight (fit - target)|."""
    a = np.stack([x ** p for p in powers], axis=1)
    t, wt = target(x), weight(x)
    w = np.full_like(x, 1.0 / len(x))
    for _ in range(iters):
        sw = np.sqrt(w) * wt
        c, *_ = np.linalg.lstsq(a * sw[:, None], t * sw, rcond=None)
        e = np.abs((a @ c - t) * wt)
        w = w * e
        w /= w.sum()
    c32 = c.astype(np.float32).astype(np.float64)
    return c32, float(np.max(np.abs((a @ c32 - t) * wt)))


def main() -> None:
    r = np.linspace(1e-6, np.pi / 4, 20001)
    t = np.linspace(1e-6, 1.0, 40001)
    fits = {
        "S": lawson([3, 5, 7], lambda x: np.sin(x) - x, lambda x: 1 / np.sin(x), r),
        "C": lawson([4, 6, 8], lambda x: np.cos(x) - 1 + x * x / 2, lambda x: np.ones_like(x), r),
        "A": lawson([2 * k + 3 for k in range(9)], lambda x: np.arctan(x) - x, lambda x: 1 / np.arctan(x), t),
    }
    for name, (c, err) in fits.items():
        print(f"{name}: " + ", ".join(f"{v:.9e}f" for v in c) + f"   (max weighted error {err:.2e})")


if __name__ == "__main__":
    main()
