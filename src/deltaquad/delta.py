"""Delta manipulator: kinematics (thesis 3.2) and dynamics (thesis 3.3) over the C++ core.

Every function takes a :class:`~deltaquad.DeltaGeometry` and arrays whose last
axis has length 3, a single point ``(3,)`` or a batch ``(N, 3)``; the loop over
points runs in C++. Positions are in the Delta base frame D (metres), joint
angles in radians (docs/conventions.md).

Reachability means: the loop closure has a real solution (knee-out branch),
every actuated joint is within ``[theta_min, theta_max]`` and every passive
joint's swing is within ``passive_max``. With ``strict=True`` (default) the
first failing point raises :class:`~deltaquad.UnreachableError` naming it and
the reason; with ``strict=False`` its row is NaN.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import _core
from .errors import SingularError, UnreachableError
from .geometry import DeltaGeometry

__all__ = [
    "inverse_kinematics",
    "static_load",
    "forward_kinematics",
    "jacobian",
    "inverse_jacobian",
    "singularity",
    "passive_angles",
    "elbows",
    "reachability",
    "joint_motion",
    "actuator_torques",
    "base_reaction",
    "inertia_cancellation",
    "BaseReaction",
    "MODELS",
    "ARM_AZIMUTH",
]

#: Arm azimuths phi_i about +z from +x [rad] (docs/conventions.md).
ARM_AZIMUTH = (-math.pi / 2, math.pi / 6, 5 * math.pi / 6)

_STATUS = {s.value: s.name for s in _core.Status}


def _arr(x) -> np.ndarray:
    return x if type(x) is np.ndarray and x.dtype == np.float64 else np.asarray(x, dtype=np.float64)


def _row(a: np.ndarray, k: int) -> np.ndarray:
    return a.reshape(-1, 3)[k]


def _explain(g: DeltaGeometry, p: np.ndarray, code: int) -> str:
    """Why a reachable-looking point failed a limit: names joint, value, limit."""
    reason = _STATUS.get(code, str(code))
    if reason == "joint_limit":
        th, *_ = _core.delta_ik(g.native, p, False)
        for i, t in enumerate(th):
            if not g.theta_min <= t <= g.theta_max:
                return (f"joint {i + 1} angle {math.degrees(t):.2f} deg outside "
                        f"[{math.degrees(g.theta_min):.2f}, {math.degrees(g.theta_max):.2f}] deg")
    if reason == "passive_limit":
        beta = _core.delta_passive_angles(g.native, p)
        i = int(np.argmax(np.abs(beta)))
        return (f"passive joint {i + 1} swing {math.degrees(beta[i]):.2f} deg beyond "
                f"+-{math.degrees(g.passive_max):.2f} deg")
    if reason == "unreachable":
        return ("outside the arms' reach (no real loop-closure solution, or above the plane of the elbows: "
                "the other assembly mode)")
    if reason == "invalid_input" and not np.all(np.isfinite(p)):
        return "a coordinate is not finite (NaN or inf)"
    return reason


def _fmt(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in v) + "]"


def _blame_motion(pa: np.ndarray, bad: int, inputs: dict) -> str | None:
    """For an invalid_input row whose point is finite: the input (v, a, ...) at fault."""
    for name, arr in inputs.items():
        row = arr.reshape(-1, arr.shape[-1])
        r = row[bad] if len(row) > 1 else row[0]
        if not np.all(np.isfinite(r)):
            return f"{name} = {_fmt(r)} is not finite (NaN or inf)"
    rows = {name: (arr.reshape(-1, arr.shape[-1]) if arr.ndim else arr) for name, arr in inputs.items()}
    mags = ", ".join(f"max |{name}_i| = {np.abs(r[bad] if len(r) > 1 else r[0]).max():.3g}"
                     for name, r in rows.items())
    return f"the result overflows (not finite) for {mags}: the rates are beyond any physical trajectory"


def _raise_unreachable(g, what: str, a: np.ndarray, bad: int, code: int, nbad: int, explain: bool,
                       inputs: dict | None = None) -> None:
    pt = _row(a, bad)
    n = a.size // 3
    where = f" (row {bad} of {n}; {nbad} failed)" if a.ndim > 1 else ""
    reason = _STATUS.get(code, str(code))
    if reason == "invalid_input":
        if not np.all(np.isfinite(pt)):
            raise UnreachableError(f"{what} {_fmt(pt)}{where} is invalid: a coordinate is not finite (NaN or inf)",
                                   index=bad, point=pt.copy(), reason=reason)
        if inputs:
            raise UnreachableError(f"{what} {_fmt(pt)}{where}: {_blame_motion(a, bad, inputs)}",
                                   index=bad, point=pt.copy(), reason=reason)
    detail = _explain(g, pt, code) if explain else reason
    raise UnreachableError(
        f"{what} [{pt[0]:.6g}, {pt[1]:.6g}, {pt[2]:.6g}]{where} is not reachable: {detail}",
        index=bad, point=pt.copy(), reason=_STATUS.get(code, str(code)))


def inverse_kinematics(g: DeltaGeometry, p, *, strict: bool = True, check_limits: bool = True) -> np.ndarray:
    """Joint angles theta [rad] for platform position(s) p [m] in D.

    Closed form per arm (eq. 3.2 re-derived, tangent half-angle), knee-out
    branch. ``check_limits=False`` drops the joint and passive limits and keeps
    only the geometric reach.
    """
    a = _arr(p)
    theta, bad, code, nbad = _core.delta_ik(g.native, a, check_limits)
    if bad >= 0 and strict:
        _raise_unreachable(g, "point", a, bad, code, nbad, explain=True)
    return theta


def forward_kinematics(g: DeltaGeometry, theta, *, strict: bool = True, check_limits: bool = True) -> np.ndarray:
    """Platform position(s) p [m] in D for joint angles theta [rad].

    Closed form: the intersection of the three spheres of radius lower_arm
    centred at the elbows shifted by the platform joint offsets, the solution
    below the base (thesis 3.2.2 / appendix C, re-derived as trilateration).
    """
    a = _arr(theta)
    p, bad, code, nbad = _core.delta_fk(g.native, a, check_limits)
    if bad >= 0 and strict:
        _raise_unreachable(g, "joint vector", a, bad, code, nbad, explain=False)
    return p


def _jac(g, theta, inverse: bool, strict: bool) -> np.ndarray:
    a = _arr(theta)
    J, bad, code, nbad = _core.delta_jacobian(g.native, a, inverse)
    if bad >= 0 and strict:
        pt = _row(a, bad)
        reason = _STATUS.get(code, str(code))
        msg = f"Jacobian at joint vector [{pt[0]:.6g}, {pt[1]:.6g}, {pt[2]:.6g}] rad failed: {reason}"
        if reason == "singular":
            raise SingularError(msg, index=bad, point=pt.copy())
        raise UnreachableError(msg, index=bad, point=pt.copy(), reason=reason)
    return J


def jacobian(g: DeltaGeometry, theta, *, strict: bool = True) -> np.ndarray:
    """J(theta) with pdot = J @ thetadot, (3,3) or (N,3,3) [m/rad].

    eq. 3.6, J = J_p^-1 J_q, re-derived from |s_i|^2 = l^2: row i of J_p is the
    link vector s_i, J_q = diag(s_i . d elbow_i / d theta_i). A (near-)singular
    J_p raises :class:`~deltaquad.SingularError` (NaN rows with strict=False).
    """
    return _jac(g, theta, False, strict)


def inverse_jacobian(g: DeltaGeometry, theta, *, strict: bool = True) -> np.ndarray:
    """J^-1 = J_q^-1 J_p, thetadot = J^-1 @ pdot [rad/m]; singular when an arm is stretched or folded."""
    return _jac(g, theta, True, strict)


def singularity(g: DeltaGeometry, theta) -> np.ndarray:
    """Singularity measures (..., 3): [sigma_min(J_p)/l, cond(J_p), min|J_q_i|/(L l)], dimensionless.

    Small ``sigma_min`` / large ``cond``: direct (type-2) singularity, the
    platform gains freedom. Small ``jq_min``: inverse (type-1), an arm is
    stretched or folded and loses a direction of motion. NaN rows where FK fails.
    """
    out, *_ = _core.delta_singularity(g.native, _arr(theta))
    return out


def passive_angles(g: DeltaGeometry, p) -> np.ndarray:
    """Passive-joint swing of each arm [rad], (..., 3): angle between lower link i and its upper arm's plane."""
    return _core.delta_passive_angles(g.native, _arr(p))


def elbows(g: DeltaGeometry, theta) -> np.ndarray:
    """Elbow positions in D [m], (..., 3, 3), row i the elbow of arm i (thesis 3.2, docs/conventions.md)."""
    return _core.delta_elbows(g.native, _arr(theta))


def reachability(g: DeltaGeometry, p) -> np.ndarray:
    """Core status code per point (uint8): 0 reachable, else the first failed check (see ``_core.Status``)."""
    return _core.delta_reachability(g.native, _arr(p))


def joint_motion(g: DeltaGeometry, p, v, a, *, strict: bool = True, check_limits: bool = True):
    """Joint angles, rates and accelerations (theta, theta_dot, theta_ddot) along a platform trajectory.

    From the loop closure differentiated once and twice (see delta_kinematics.hpp):
    theta_dot_i = s_i.v / (s_i.e_i), theta_ddot_i = (s_i.a + |sdot_i|^2 - s_i.e2_i theta_dot_i^2) / (s_i.e_i).
    """
    pa = _arr(p)
    va, aa = _arr(v), _arr(a)
    th, td, tdd, bad, code, nbad = _core.delta_joint_motion(g.native, pa, va, aa, check_limits)
    if bad >= 0 and strict:
        _raise_unreachable(g, "point", pa, bad, code, nbad, explain=True, inputs={"v": va, "a": aa})
    return th, td, tdd


# ----------------------------------------------------------------------------- dynamics (thesis 3.3)

#: Dynamics variants (docs/dynamics.md, "Model variants").
MODELS = ("full", "lumped", "thesis")
GRAVITY_D = (0.0, 0.0, -_core.GRAVITY)  # level: gravity in D [m/s^2]


@dataclasses.dataclass(frozen=True)
class BaseReaction:
    """Wrench the arm exerts on the airframe, weight included, per sample (N,3) arrays.

    ``force_D`` [N] and ``torque_D`` [N m] about the Delta base origin in frame D;
    ``force_B``, ``torque_B`` the same wrench about the vehicle's centre of mass in the
    body frame (torque_B = torque_D + r_BD x force_D, r_BD the mount offset); ``tau``
    the actuator torques [N m]; ``rod_tension`` [N] and ``couple`` [N m] the internal
    loads (force of the platform on each rod along it, > 0 tension; the couple each
    parallelogram carries about u_i x s_i).
    """

    force_D: np.ndarray
    torque_D: np.ndarray
    force_B: np.ndarray
    torque_B: np.ndarray
    tau: np.ndarray
    rod_tension: np.ndarray
    couple: np.ndarray


def _model(model: str) -> "_core.DeltaModel":
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is invalid: must be one of {MODELS}")
    return getattr(_core.DeltaModel, model)


def _dynamics(g, m, p, v, a, gravity_D, model, mount_offset_B, strict, check_limits):
    pa, va, aa, ga, ra = _arr(p), _arr(v), _arr(a), _arr(gravity_D), _arr(mount_offset_B)
    if strict:
        for name, arr in (("gravity_D", ga), ("mount_offset_B", ra)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} = {np.array2string(arr, threshold=12)} is invalid: must be finite")
    out = _core.delta_dynamics(g.native, m.native, pa, va, aa, ga, _model(model), ra, check_limits)
    bad, code, nbad = out[-3:]
    if bad >= 0 and strict:
        if _STATUS.get(code) == "singular":
            pt = _row(pa, bad)
            raise SingularError(f"dynamics at point [{pt[0]:.6g}, {pt[1]:.6g}, {pt[2]:.6g}] failed: singular "
                                f"(rod directions or parallelogram couple axes coplanar)", index=bad, point=pt.copy())
        _raise_unreachable(g, "point", pa, bad, code, nbad, explain=_STATUS.get(code) != "invalid_input",
                           inputs={"v": va, "a": aa, "gravity_D": ga, "mount_offset_B": ra})
    return out[:-3]


def actuator_torques(g: DeltaGeometry, m, p, v, a, *, gravity_D=GRAVITY_D, model: str = "full",
                     strict: bool = True, check_limits: bool = True) -> np.ndarray:
    """Actuator torques tau [N m] (..., 3) for a platform trajectory (p [m], v [m/s], a [m/s^2]) in D.

    eq. 3.7 with theta_dot, theta_ddot from the Jacobian and its derivative and the
    rod forces from the platform's force balance (eq. 3.8 in matrix form, re-derived as
    a Newton-Euler solve, see delta_dynamics.hpp). ``gravity_D`` [m/s^2], (3,) or (N,3):
    gravity expressed in D (the airframe tilts). ``model``: ``"full"`` (default),
    ``"lumped"`` or ``"thesis"`` (same torques as lumped: eq. 3.7-3.8).
    """
    return _dynamics(g, m, p, v, a, gravity_D, model, (0.0, 0.0, 0.0), strict, check_limits)[0]


def base_reaction(g: DeltaGeometry, m, p, v, a, *, gravity_D=GRAVITY_D, model: str = "full",
                  mount_offset_B=(0.0, 0.0, 0.0), strict: bool = True, check_limits: bool = True) -> BaseReaction:
    """Reaction wrench of the arm on the airframe (:class:`BaseReaction`), weight included.

    ``"full"``: Newton-Euler of every moving body, parallelogram couples and the lower
    links' rotational inertia included (equals weight minus the arm's momentum rate).
    ``"lumped"``: thesis table 3.1 lumping, same mechanics. ``"thesis"``: eq. 3.9, the
    torque is only the reaction of the actuator torques, -sum tau_i u_i (no z part).
    ``mount_offset_B`` [m]: position of the D origin in the body frame B.
    """
    tau, fD, tD, fB, tB, T, K = _dynamics(g, m, p, v, a, gravity_D, model, mount_offset_B, strict, check_limits)
    return BaseReaction(force_D=fD, torque_D=tD, force_B=fB, torque_B=tB, tau=tau, rod_tension=T, couple=K)


def static_load(g: DeltaGeometry, m, theta, *, gravity_D=GRAVITY_D, model: str = "full",
                strict: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The servos' static load at joint angles ``theta`` [rad] (..., 3): (tau_arm, s) [N m],
    [N m / kg], tau = tau_arm + m_payload s (delta_static_load in delta_dynamics.hpp): tau_arm
    the torques holding the arm without its payload, s = -J^T gravity_D. The payload's offset
    does not enter (the parallelograms carry the platform's moment)."""
    ta = _arr(theta)
    ga = _arr(gravity_D)
    if strict and not np.all(np.isfinite(ga)):
        raise ValueError(f"gravity_D = {np.array2string(ga, threshold=12)} is invalid: must be finite")
    tau, sr, bad, code, nbad = _core.delta_static_load(g.native, m.native, ta, ga, _model(model))
    if bad >= 0 and strict:
        raise ValueError(f"static load at theta = {_fmt(_row(ta, bad))} rad failed: {_STATUS.get(code, code)} "
                         f"({nbad} of the inputs)")
    return tau, sr


def inertia_cancellation(g: DeltaGeometry, m, p, a_W, *, R_WB=None, strict: bool = True,
                         check_limits: bool = True) -> np.ndarray:
    """Inertia-cancellation torques tau_I [N m] (..., 3), eq. 3.10: tau_I = J^T (m_p + m_payload) a_p.

    ``a_W`` [m/s^2]: the platform's acceleration in the world frame, rotated into D by
    ``R_WB`` (body to world, (3,3) or (N,3,3); identity by default; D axes = B axes).
    """
    pa = _arr(p)
    R = np.eye(3) if R_WB is None else _arr(R_WB)
    tau, bad, code, nbad = _core.delta_inertia_cancellation(g.native, m.native, pa, _arr(a_W), R, check_limits)
    if bad >= 0 and strict:
        _raise_unreachable(g, "point", pa, bad, code, nbad, explain=_STATUS.get(code) != "invalid_input")
    return tau
