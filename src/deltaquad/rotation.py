"""Attitude conversions of the flight core (``core/include/dq/rotation.hpp``), batched.

Quaternions are (w, x, y, z), MuJoCo's order, and map body to world (q_WB). Euler
angles are roll, pitch, yaw in the ZYX convention of eq. 3.1 (R_WB = Rz(yaw) Ry(pitch)
Rx(roll)), in radians. The same functions run in the C++ controller port and in the
plant, so an angle read in Python is the angle the controller flew on.
"""

from __future__ import annotations

import numpy as np

from . import _core

#: |g| of the simulated world and of the controller's model [m/s^2] (dq::kGravity).
GRAVITY: float = _core.GRAVITY
#: Standard gravity, the unit "g" of sensor ranges [m/s^2] (dq::kStandardGravity).
STANDARD_GRAVITY: float = _core.STANDARD_GRAVITY


def euler_from_quat(q) -> np.ndarray:
    """roll, pitch, yaw [rad] of quaternions q_WB: (..., 4) -> (..., 3); any non-zero length."""
    return _core.euler_from_quat(np.asarray(q, dtype=float))


def rotation_from_quat(q) -> np.ndarray:
    """R_WB of quaternions q_WB: (..., 4) -> (..., 3, 3), normalised first."""
    return _core.rotation_from_quat(np.asarray(q, dtype=float))


def gravity_W() -> np.ndarray:
    """(0, 0, -GRAVITY) [m/s^2]: gravity in the world frame (z up)."""
    return np.array([0.0, 0.0, -GRAVITY])


__all__ = ["GRAVITY", "STANDARD_GRAVITY", "euler_from_quat", "rotation_from_quat", "gravity_W"]
