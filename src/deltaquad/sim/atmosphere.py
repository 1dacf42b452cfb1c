"""Atmosphere and wind parameters (mirrors of ``dqp::AtmosphereParams`` and
``dqp::WindParams``, ``plant/include/dqp/atmosphere.hpp``, ``wind.hpp``).

ISA troposphere with a temperature offset gives the air density of the rotor and drag
models. Wind is a steady mean plus Dryden turbulence (MIL-F-8785C) in the body drag;
:meth:`WindParams.low_altitude` derives the turbulence from the height and the 20 ft
wind speed with the MIL-F-8785C low-altitude rules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import _plant
from ..params import param
from ._mirror import check_finite, check_finite_positive, check_range, check_vector, to_native

FT = 0.3048


@dataclass(frozen=True)
class AtmosphereParams:
    field_elevation: float = param(222.0, "m", "assumed: Urbana-Champaign, IL (UIUC, where the thesis was done)")
    temperature_offset: float = param(0.0, "K", "assumed: ISA day")

    def __post_init__(self) -> None:
        check_range(self, "field_elevation", -400.0, 11000.0, "m (ISA troposphere)")
        check_range(self, "temperature_offset", -60.0, 60.0, "K")

    def native(self) -> _plant.AtmosphereParams:
        return to_native(self, _plant.AtmosphereParams())

    def density(self, height: float = 0.0) -> float:
        """ISA density at ``height`` above the field [kg/m^3]."""
        return _plant.isa_density(self.native(), float(height))


@dataclass(frozen=True)
class WindParams:
    mean: tuple = param((0.0, 0.0, 0.0), "m/s", "assumed: still air indoors (the thesis' lab)")
    sigma: tuple = param((0.0, 0.0, 0.0), "m/s", "assumed: no turbulence unless the scenario sets it")
    length_scale: tuple = param((5.0, 5.0, 1.0), "m",
                                "MIL-F-8785C low altitude at ~1 m: L_w = h, L_u = L_v longer (assumed 5 m)")
    airspeed_floor: float = param(1.0, "m/s", "assumed: frozen-turbulence speed when the mean wind is calm")

    def __post_init__(self) -> None:
        check_vector(self, "mean")
        check_vector(self, "sigma", nonneg=True)
        check_vector(self, "length_scale", positive=True)
        check_finite_positive(self, "airspeed_floor")

    def native(self) -> _plant.WindParams:
        return to_native(self, _plant.WindParams())

    @staticmethod
    def low_altitude(height: float, w20: float, direction_deg: float = 0.0) -> "WindParams":
        """MIL-F-8785C low-altitude Dryden turbulence (h < 1000 ft) at ``height`` [m] for a
        20 ft wind speed ``w20`` [m/s] blowing towards ``direction_deg`` (from +x, about +z):
        sigma_w = 0.1 w20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4,
        L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2 (h in ft); mean = w20."""
        h = max(float(height), 0.1) / FT
        base = 0.177 + 0.000823 * h
        sw = 0.1 * w20
        su = sw / base**0.4
        Lu = h / base**1.2 * FT
        a = math.radians(direction_deg)
        return WindParams(mean=(w20 * math.cos(a), w20 * math.sin(a), 0.0), sigma=(su, su, sw),
                          length_scale=(Lu, Lu, h * FT))


def dryden_psd(p: WindParams, f_hz, axis: int):
    """One-sided Dryden PSD of turbulence component ``axis`` (0 u, 1 v, 2 w) over
    frequency [Hz], in (m/s)^2/Hz (= 2 pi Phi(2 pi f))."""
    import numpy as np

    V = max(math.sqrt(sum(x * x for x in p.mean)), p.airspeed_floor)
    L, s = p.length_scale[axis], p.sigma[axis]
    w = 2 * np.pi * np.asarray(f_hz, dtype=float)
    x = (L * w / V) ** 2
    if axis == 0:
        phi = s * s * 2 * L / (np.pi * V) / (1 + x)
    else:
        phi = s * s * L / (np.pi * V) * (1 + 3 * x) / (1 + x) ** 2
    return 2 * np.pi * phi
