"""Battery model parameters (mirror of ``dqp::BatteryParams``, ``plant/include/dqp/battery.hpp``).

V = cells OCV(soc) - I R,  d soc / dt = -I / (3600 C),  E = int V I dt; empty when
soc <= 0 or V < cells v_cutoff_cell for hold_time (the flight then ends, logged).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import _plant
from ..params import param
from ._mirror import check_finite_positive, check_nonneg, check_range, check_vector, fail, to_native

LIPO_OCV = (3.00, 3.45, 3.68, 3.74, 3.77, 3.79, 3.82, 3.87, 3.92, 4.03, 4.20)


@dataclass(frozen=True)
class BatteryParams:
    """3S LiPo, 9.5 Wh (thesis 2.1)."""

    cells: int = param(3, "-", "thesis 2.1: 3S LiPo")
    capacity_Ah: float = param(0.841, "A h", "thesis 2.1: 9.5 Wh over the OCV curve's mean 11.30 V "
                                "(about 850 mAh)")
    resistance: float = param(0.045, "ohm", "assumed: 15 mOhm per cell, typical of an 850 mAh 45C LiPo")
    soc_initial: float = param(1.0, "-", "assumed: fully charged at take-off")
    v_cutoff_cell: float = param(3.3, "V", "assumed: usual loaded cut-off of a LiPo cell")
    hold_time: float = param(0.2, "s", "assumed: ignores sag spikes shorter than this")
    avionics_current: float = param(0.15, "A", "assumed: Crazyflie 2.0, radio, servo logic, markers")
    ocv: tuple = param(LIPO_OCV, "V", "assumed: typical LiPo cell open-circuit voltage at soc 0, 0.1, ..., 1")

    def __post_init__(self) -> None:
        if not isinstance(self.cells, int) or isinstance(self.cells, bool) or not 1 <= self.cells <= 12:
            raise fail(self, "cells", self.cells, "an integer within [1, 12]")
        check_finite_positive(self, "capacity_Ah")
        check_finite_positive(self, "resistance")
        check_range(self, "soc_initial", 0.0, 1.0)
        check_finite_positive(self, "v_cutoff_cell")
        check_nonneg(self, "hold_time")
        check_nonneg(self, "avionics_current")
        ocv = check_vector(self, "ocv", 11, positive=True)
        if any(b < a for a, b in zip(ocv, ocv[1:])):
            raise fail(self, "ocv", self.ocv, "non-decreasing with soc")

    @property
    def energy_Wh(self) -> float:
        """Rated energy: capacity times the mean open-circuit voltage over soc [W h]."""
        o = self.ocv
        mean = sum((a + b) / 2 for a, b in zip(o, o[1:])) / (len(o) - 1)
        return self.capacity_Ah * self.cells * mean

    def native(self) -> _plant.BatteryParams:
        return to_native(self, _plant.BatteryParams())
