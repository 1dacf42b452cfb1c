"""Reference airframe (thesis 2.1, 3.1): a Crazyflie 2.0 flight controller on a
brushless frame with 7-inch two-blade carbon propellers.

Frame and rotor layout are documented in ``core/include/dq/quadrotor.hpp``.
Take-off mass with the Delta arm is about 1.10 kg (assumed, docs/conventions.md): this
airframe (1.00 kg, including battery and the three servo housings) plus the
arm's moving links and platform (about 0.1 kg, see DeltaInertia), for a
thrust-to-weight ratio of about 2.2 at 2.4 kgf maximum thrust.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core
from .params import check_finite_positive, fail, param

G0 = 9.80665  # standard gravity [m/s^2]


@dataclass(frozen=True)
class QuadParams:
    """Airframe mass properties and propulsion constants, SI."""

    mass: float = param(1.00, "kg", "assumed: 1.10 kg take-off minus ~0.1 kg of moving arm parts")
    inertia: tuple[float, float, float] = param(
        (3.5e-3, 3.5e-3, 6.0e-3), "kg m^2",
        "assumed: 4 x 45 g motors at 0.15 m on the diagonals plus a compact 0.82 kg core")
    arm_length: float = param(0.15, "m", "assumed: 7-inch (178 mm) propellers on a ~300 mm diagonal frame")
    k_F: float = param(3.0e-6, "N/(rad/s)^2",
                       "thesis 2.1: 2.4 kgf total max thrust -> 5.89 N per rotor at omega_max = 1400 rad/s")
    k_Q: float = param(4.8e-8, "N m/(rad/s)^2", "assumed: torque/thrust ratio 16 mm, typical of 7-inch two-blade props")
    omega_max: float = param(1400.0, "rad/s", "assumed: ~13400 rpm, 7-inch prop on a 3S LiPo (thesis 2.1)")
    omega_min: float = param(100.0, "rad/s", "assumed: armed idle speed")
    motor_tau: float = param(0.035, "s", "assumed: rotor speed time constant of a 7-inch prop on a 22xx motor")
    delta_mount_B: tuple[float, float, float] = param(
        (0.0, 0.0, -0.04), "m", "assumed: Delta base plate 40 mm below the airframe's centre of mass")

    def __post_init__(self) -> None:
        for name in ("mass", "arm_length", "k_F", "k_Q", "omega_max", "motor_tau"):
            check_finite_positive(self, name)
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape != (3,) or not np.all(np.isfinite(inertia)) or not np.all(inertia > 0):
            raise fail(self, "inertia", self.inertia, "three finite positive principal moments (Ixx, Iyy, Izz)")
        ix, iy, iz = inertia
        if ix + iy < iz or iy + iz < ix or ix + iz < iy:
            raise fail(self, "inertia", self.inertia, "a physical tensor (each moment <= sum of the other two)")
        if not (math.isfinite(self.omega_min) and 0 <= self.omega_min < self.omega_max):
            raise fail(self, "omega_min", self.omega_min, f"within [0, omega_max = {self.omega_max}) rad/s")
        mount = np.asarray(self.delta_mount_B, dtype=float)
        if mount.shape != (3,) or not np.all(np.isfinite(mount)):
            raise fail(self, "delta_mount_B", self.delta_mount_B, "a finite 3-vector in metres")
        native = _core.QuadParams()
        for name in ("mass", "arm_length", "k_F", "k_Q", "omega_max", "omega_min", "motor_tau"):
            setattr(native, name, float(getattr(self, name)))
        native.inertia = inertia
        native.delta_mount_B = mount
        if _core.quad_validate(native) != _core.Status.ok:
            raise ValueError(f"core rejected {self!r}")
        object.__setattr__(self, "_native", native)

    @property
    def native(self) -> _core.QuadParams:
        return self._native  # type: ignore[attr-defined]

    @property
    def max_thrust(self) -> float:
        """Total thrust at omega_max on every rotor [N]."""
        return 4 * self.k_F * self.omega_max**2

    def rotor_positions(self) -> np.ndarray:
        """(4, 3) rotor positions in B [m], numbered as in quadrotor.hpp."""
        return np.array([_core.rotor_position(self.native, i) for i in range(4)])

    @staticmethod
    def rotor_spins() -> np.ndarray:
        """(4,) +1 for CCW rotors seen from above, -1 for CW."""
        return np.array([_core.rotor_spin(i) for i in range(4)])
