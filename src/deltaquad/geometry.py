"""Delta manipulator geometry (thesis 3.2, table 3.1; conventions of docs/conventions.md).

The reference geometry is assumed (the thesis gives no dimensions): it is sized
so that the platform reaches the thesis' scenario, an 80 mm lateral offset to
directly below the base centre at z = -0.18 m, with every actuated joint inside
-20..80 deg and every passive joint inside the Bezier flexures' +-81 deg. The
actuated limits default wider (-30..100 deg, set by collisions, assumed; the
RX-24F itself turns 300 deg) so that they cut the workspace as little as the
airframe allows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import _core
from .params import check_finite, check_finite_positive, fail, param

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class DeltaGeometry:
    """Kinematic parameters of the Delta arm, SI units, angles in radians."""

    base_radius: float = param(0.07, "m", "assumed: fits under a 7-inch frame's centre plate (thesis 2.1)")
    platform_radius: float = param(0.025, "m", "assumed: room for a small gripper")
    upper_arm: float = param(0.10, "m", "assumed: reaches the thesis' 80 mm lateral move")
    lower_arm: float = param(0.20, "m", "assumed: 2x upper arm, a common Delta ratio")
    theta_min: float = param(-30 * _DEG, "rad",
                             "assumed: elbows stay below the propeller discs; wider than the -20 deg the workspace needs")
    theta_max: float = param(100 * _DEG, "rad",
                             "assumed: before the upper arm folds onto its lower link; wider than the 80 deg the workspace needs")
    passive_max: float = param(81 * _DEG, "rad", "thesis fig. 2.3: Bezier flexure joints, about +-81 deg")

    def __post_init__(self) -> None:
        for name in ("base_radius", "platform_radius", "upper_arm", "lower_arm"):
            check_finite_positive(self, name)
        tmin = check_finite(self, "theta_min")
        tmax = check_finite(self, "theta_max")
        if not tmin < tmax:
            raise fail(self, "theta_max", self.theta_max, f"> theta_min = {self.theta_min!r}")
        pmax = check_finite_positive(self, "passive_max")
        if pmax > math.pi / 2:
            raise fail(self, "passive_max", self.passive_max, f"<= pi/2 = {math.pi / 2:.6f} rad")
        gap = abs(self.base_radius - self.platform_radius) - self.upper_arm
        if not self.lower_arm > gap:
            raise fail(
                self,
                "lower_arm",
                self.lower_arm,
                f"> |base_radius - platform_radius| - upper_arm = {gap:.6g} m (else the arm cannot close)",
            )
        native = _core.DeltaGeometry()
        for name in ("base_radius", "platform_radius", "upper_arm", "lower_arm", "theta_min", "theta_max", "passive_max"):
            setattr(native, name, float(getattr(self, name)))
        if _core.delta_validate(native) != _core.Status.ok:  # the core's own check agrees
            raise ValueError(f"core rejected geometry {self!r}")
        object.__setattr__(self, "_native", native)

    @property
    def native(self) -> _core.DeltaGeometry:
        """The core struct (cached)."""
        return self._native  # type: ignore[attr-defined]
