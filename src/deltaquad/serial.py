"""Serial 3-DoF arm (base yaw, shoulder, elbow) for the comparison of thesis 6.1.4,
over the C++ core (core/include/dq/serial_arm.hpp).

Same conventions as :mod:`deltaquad.delta`: frame D, SI units, (3,) or (N,3) arrays
with the loop in C++, :class:`~deltaquad.UnreachableError` / :class:`~deltaquad.SingularError`
with ``strict=True`` (NaN rows otherwise). Joint angles q = (yaw, shoulder, elbow) [rad].
"""

from __future__ import annotations

import numpy as np

from . import _core
from .delta import GRAVITY_D, BaseReaction
from .errors import SingularError, UnreachableError
from .inertia import SerialArm

__all__ = ["forward_kinematics", "inverse_kinematics", "jacobian", "joint_motion", "inverse_dynamics",
           "actuator_torques", "base_reaction", "inertia_cancellation"]

_STATUS = {s.value: s.name for s in _core.Status}


def _arr(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _raise(what: str, a: np.ndarray, bad: int, code: int, nbad: int) -> None:
    pt = a.reshape(-1, 3)[bad]
    reason = _STATUS.get(code, str(code))
    where = f" (row {bad} of {a.size // 3}; {nbad} failed)" if a.ndim > 1 else ""
    msg = f"{what} [{pt[0]:.6g}, {pt[1]:.6g}, {pt[2]:.6g}]{where} failed: {reason}"
    if reason == "singular":
        raise SingularError(msg, index=bad, point=pt.copy())
    raise UnreachableError(msg, index=bad, point=pt.copy(), reason=reason)


def forward_kinematics(s: SerialArm, q) -> np.ndarray:
    """Tool-point position [m] in D: R_z(q1) [a2 c2 + a3 c23, 0, -d1 - a2 s2 - a3 s23]."""
    return _core.serial_fk(s.native, _arr(q))


def inverse_kinematics(s: SerialArm, p, *, yaw_hint: float = 0.0, strict: bool = True) -> np.ndarray:
    """Joint angles [rad], elbow-up branch; on the yaw axis the yaw keeps the previous
    row's value (the first row's: ``yaw_hint``)."""
    a = _arr(p)
    q, bad, code, nbad = _core.serial_ik(s.native, a, float(yaw_hint))
    if bad >= 0 and strict:
        _raise("point", a, bad, code, nbad)
    return q


def jacobian(s: SerialArm, q, *, strict: bool = True) -> np.ndarray:
    """J(q) with pdot = J qdot [m/rad], (3,3) or (N,3,3)."""
    a = _arr(q)
    J, bad, code, nbad = _core.serial_jacobian(s.native, a)
    if bad >= 0 and strict:
        _raise("joint vector", a, bad, code, nbad)
    return J


def joint_motion(s: SerialArm, p, v, a, *, yaw_hint: float = 0.0, strict: bool = True):
    """(q, qd, qdd) along a tool trajectory (p, v, a) in D (planar decomposition, serial_arm.hpp)."""
    pa = _arr(p)
    q, qd, qdd, bad, code, nbad = _core.serial_joint_motion(s.native, pa, _arr(v), _arr(a), float(yaw_hint))
    if bad >= 0 and strict:
        _raise("point", pa, bad, code, nbad)
    return q, qd, qdd


def inverse_dynamics(s: SerialArm, q, qd, qdd, *, gravity_D=GRAVITY_D):
    """Recursive Newton-Euler: (tau [N m], force_D [N], torque_D [N m]) for a joint trajectory.

    force_D, torque_D: the wrench the arm exerts on its base (about the D origin, weight
    included); gravity_D [m/s^2] (3,) or (N,3)."""
    qa = _arr(q)
    tau, f, t, bad, code, nbad = _core.serial_inverse_dynamics(s.native, qa, _arr(qd), _arr(qdd), _arr(gravity_D))
    if bad >= 0:
        _raise("joint vector", qa, bad, code, nbad)
    return tau, f, t


def actuator_torques(s: SerialArm, p, v, a, *, gravity_D=GRAVITY_D, yaw_hint: float = 0.0,
                     strict: bool = True) -> np.ndarray:
    """Joint torques [N m] for a tool trajectory (p, v, a) in D (IK, joint motion, RNEA)."""
    return base_reaction(s, p, v, a, gravity_D=gravity_D, yaw_hint=yaw_hint, strict=strict).tau


def base_reaction(s: SerialArm, p, v, a, *, gravity_D=GRAVITY_D, mount_offset_B=(0.0, 0.0, 0.0),
                  yaw_hint: float = 0.0, strict: bool = True) -> BaseReaction:
    """Wrench of the serial arm on the airframe (:class:`~deltaquad.delta.BaseReaction`;
    rod_tension and couple are NaN: the serial arm has none)."""
    q, qd, qdd = joint_motion(s, p, v, a, yaw_hint=yaw_hint, strict=strict)
    ok = np.isfinite(q).all(axis=-1)
    qs = np.where(ok[..., None], q, 0.0)
    tau, f, t = inverse_dynamics(s, qs, np.where(ok[..., None], qd, 0.0), np.where(ok[..., None], qdd, 0.0),
                                 gravity_D=gravity_D)
    nan = np.full_like(f, np.nan)
    f, t, tau = (np.where(ok[..., None], x, np.nan) for x in (f, t, tau))
    fB, tB = _core.wrench_to_body(f, t, _arr(mount_offset_B))
    return BaseReaction(force_D=f, torque_D=t, force_B=fB, torque_B=tB, tau=tau, rod_tension=nan, couple=nan)


def inertia_cancellation(s: SerialArm, q, a_W, *, R_WB=None, strict: bool = True) -> np.ndarray:
    """tau_I = J^T m_payload a_D, the serial analogue of eq. 3.10 [N m]."""
    qa = _arr(q)
    R = np.eye(3) if R_WB is None else _arr(R_WB)
    tau, bad, code, nbad = _core.serial_inertia_cancellation(s.native, qa, _arr(a_W), R)
    if bad >= 0 and strict:
        _raise("joint vector", qa, bad, code, nbad)
    return tau
