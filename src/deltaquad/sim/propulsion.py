"""Propulsion model parameters (mirror of ``dqp::PropulsionParams``,
``plant/include/dqp/propulsion.hpp``).

Per rotor: ESC command u in [0, 1] -> steady speed max(omega_min, u omega_max V / V_nom),
reached through a first-order lag motor_tau; thrust k_F (rho / rho_ref) omega^2, drag
torque k_Q (rho / rho_ref) omega^2; electrical current sum(k_Q omega^3) / (efficiency V);
body drag F = -1/2 rho |v_rel| diag(C_D A) v_rel in B. The rotor constants (k_F, k_Q,
omega_max, omega_min, motor_tau) and layout come from :class:`deltaquad.QuadParams`.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import _plant
from ..params import param
from ..vehicle import QuadParams
from ._mirror import check_finite_positive, check_range, check_vector


@dataclass(frozen=True)
class PropulsionParams:
    """What the propulsion model needs beyond :class:`~deltaquad.QuadParams`."""

    rho_ref: float = param(1.225, "kg/m^3", "ISA sea level: the density k_F and k_Q are quoted at (assumed)")
    v_nominal: float = param(11.1, "V", "3S LiPo nominal 3 x 3.7 V: the voltage QuadParams.omega_max holds at")
    efficiency: float = param(0.75, "-", "assumed: brushless motor 80 % x ESC 95 % at hover load")
    drag_area: tuple = param((0.02, 0.02, 0.05), "m^2",
                             "assumed: C_D A of a 7-inch frame with the arm (side) and with the props (top)")

    def __post_init__(self) -> None:
        check_finite_positive(self, "rho_ref")
        check_finite_positive(self, "v_nominal")
        check_range(self, "efficiency", 0.05, 1.0)
        check_vector(self, "drag_area", nonneg=True)

    def native(self, quad: QuadParams) -> _plant.PropulsionParams:
        n = _plant.PropulsionParams()
        for name in ("k_F", "k_Q", "motor_tau", "omega_min", "omega_max"):
            setattr(n, name, float(getattr(quad, name)))
        n.rho_ref, n.v_nominal, n.efficiency, n.drag_area = self.rho_ref, self.v_nominal, self.efficiency, self.drag_area
        return n
