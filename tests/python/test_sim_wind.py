"""Dryden turbulence against its transfer functions: Welch PSD of long seeded records
vs. the MIL-F-8785C spectra, variances vs. sigma^2, seed reproducibility."""

import numpy as np
import pytest
from scipy import signal

from deltaquad import _plant
from deltaquad.sim.atmosphere import WindParams, dryden_psd

P = WindParams(mean=(2.0, 0.0, 0.0), sigma=(0.6, 0.5, 0.3), length_scale=(6.0, 6.0, 1.5))
DT = 0.02
N = 1_000_000  # 20000 s


@pytest.fixture(scope="module")
def record():
    return _plant.wind_run(P.native(), N, DT, 11)


def _band_ratios(x, axis):
    f, S = signal.welch(x, fs=1 / DT, nperseg=2**15)
    f_corner = max(P.mean[0], P.airspeed_floor) / (2 * np.pi * P.length_scale[axis])
    edges = np.geomspace(f_corner / 10, min(20 * f_corner, 5.0), 13)
    ratios = []
    for lo, hi in zip(edges, edges[1:]):
        sel = (f >= lo) & (f < hi)
        ratios.append(S[sel].mean() / dryden_psd(P, f[sel], axis).mean())
    return np.array(ratios)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_psd_matches_dryden(record, axis):
    x = record[:, axis] - P.mean[axis]
    r = _band_ratios(x, axis)
    # each log band (12 per record, each averaging tens of Welch bins): within 15 %
    assert np.all(np.abs(r - 1) < 0.15), r
    assert abs(np.mean(r) - 1) < 0.05, r


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_variance_is_sigma_squared(record, axis):
    x = record[:, axis] - P.mean[axis]
    assert x.var() == pytest.approx(P.sigma[axis] ** 2, rel=0.08)
    assert abs(x.mean()) < 0.1 * P.sigma[axis]


def test_turbulence_axes_follow_the_mean_wind():
    p = WindParams(mean=(0.0, 3.0, 0.0), sigma=(0.5, 0.0, 0.0))
    w = _plant.wind_run(p.native(), 20000, DT, 1)
    assert np.std(w[:, 0]) == 0.0 and np.std(w[:, 1]) > 0.1  # u along +y


def test_seeded_and_reproducible():
    a = _plant.wind_run(P.native(), 1000, DT, 5)
    b = _plant.wind_run(P.native(), 1000, DT, 5)
    c = _plant.wind_run(P.native(), 1000, DT, 6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_low_altitude_rules():
    w = WindParams.low_altitude(height=1.0, w20=5.0)
    assert w.sigma[2] == pytest.approx(0.5)
    assert w.length_scale[2] == pytest.approx(1.0)
    assert w.sigma[0] > w.sigma[2] and w.length_scale[0] > w.length_scale[2]
