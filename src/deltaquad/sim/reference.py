"""The ``[trajectory]`` table of a flight file: parsed into a
:class:`deltaquad.trajectory.Trajectory`, and sampled into the plant's setpoint table.

Layout (docs/scenarios.md)::

    [trajectory]
    settle = 15.0                 # s of hover at the start pose before experiment t = 0
    metrics = "experiment"        # metrics over the experiment window, or "whole_run"

    [trajectory.vehicle]
    position = [0.0, 0.0, 1.0]    # start, m in W (default: the first plan's start, else [0, 0, 1])
    yaw = 0.0                     # start heading, rad
    segments = [{ t = 2.0, duration = 1.0, profile = "min_jerk", position = [0.5, 0.0, 1.0] },
                { plan = "pick_shelf.toml" }]

    [trajectory.arm]
    platform = [0.0, 0.08, -0.18] # start; the KEY says the kind: platform | joints | tool
    segments = [{ t = 2.0, duration = 0.5, profile = "min_jerk", platform = [0.0, 0.0, -0.18] }]

A segment is ``{t, duration, profile, <end>}`` (``t``: start in experiment time, default
the previous segment's end; ``<end>``: the track's key, default unchanged) or
``{t, plan = "mission.toml"}``: the planned reference of a planner mission (relative to the
file), planned once per file and shared by both tracks. The arm's kind must be one the
arm type takes (Delta: platform or joints; serial arm: joints or tool); the error names
the field otherwise, so a Delta platform point is never read as joint angles.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..trajectory import ARM_ACCEPTS, ARM_KINDS, PROFILES, Feedforward, Segment, Track, Trajectory, planned_segment

REST_PLATFORM_D = (0.0, 0.0, -0.18)   # m: the Delta's rest pose, platform below the CoM (thesis 6.1.1)
HOVER_W = (0.0, 0.0, 1.0)             # m: default start, hover at 1 m

_TOP = {"settle", "metrics", "vehicle", "arm", "feedforward"}
_FF = {"t", "torque_B", "force_B"}
_VEHICLE = {"position", "yaw", "segments"}
_ARM = {"segments", "yaw_hint", *ARM_KINDS}
_SEG = {"t", "duration", "profile", "plan"}


class TrajectoryError(ValueError):
    """A ``trajectory`` field is unknown, of the wrong type or out of its limits."""


#: Shortest segment [s]: the sample times are rounded to the microsecond, and the
#: minimum-jerk polynomial's 1/T^5 overflows for far shorter ones.
DURATION_MIN = 1e-6
#: Bound of every time in a trajectory [s] (a day: no pack flies an hour); beyond it the
#: sampling arithmetic (times rounded to the microsecond) would overflow.
TIME_MAX = 1e5


def _num(v: Any, where: str, lo: float | None = None, strict_lo: bool = False, hi: float | None = None) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise TrajectoryError(f"{where} = {v!r} is invalid: must be a finite number")
    if lo is not None and (v <= lo if strict_lo else v < lo):
        raise TrajectoryError(f"{where} = {v!r} is invalid: must be {'>' if strict_lo else '>='} {lo:g}")
    if hi is not None and v > hi:
        raise TrajectoryError(f"{where} = {v!r} is invalid: must be <= {hi:g}")
    return float(v)


def _time(v: Any, where: str, lo: float | None = None, strict_lo: bool = False) -> float:
    """A time of the trajectory [s]: finite, within [-TIME_MAX, TIME_MAX] and above ``lo``."""
    t = _num(v, where, lo, strict_lo, TIME_MAX)
    if t < -TIME_MAX:
        raise TrajectoryError(f"{where} = {v!r} is invalid: must be >= {-TIME_MAX:g}")
    return t


#: Bound of every position [m], angle [rad], force [N] and torque [N m] of a trajectory:
#: far beyond any flight arena, joint or actuator; beyond it the interpolation between
#: two values (end - start) could overflow.
VALUE_MAX = 1e6


def _vec(v: Any, where: str, n: int = 3) -> np.ndarray:
    if not isinstance(v, list) or len(v) != n:
        raise TrajectoryError(f"{where} = {v!r} is invalid: must be a list of {n} numbers")
    out = np.array([_num(x, where) for x in v], float)
    if np.abs(out).max() > VALUE_MAX:
        raise TrajectoryError(f"{where} = {v!r} is invalid: each value must be within [-{VALUE_MAX:g}, {VALUE_MAX:g}]")
    return out


def _table(v: Any, where: str, keys: set) -> dict:
    if not isinstance(v, dict):
        raise TrajectoryError(f"{where} = {v!r} is invalid: must be a table")
    extra = sorted(set(v) - keys)
    if extra:
        raise TrajectoryError(f"{where}.{extra[0]} is not a field of {where} (known: {', '.join(sorted(keys))})")
    return v


class _Plans:
    """Planned references by mission file, planned once."""

    def __init__(self, base_dir: Path | None, given: dict | None = None):
        self.base_dir, self.refs = base_dir, dict(given or {})

    def get(self, name: Any, where: str):
        if not isinstance(name, str) or not name:
            raise TrajectoryError(f"{where} = {name!r} is invalid: must be a mission file name")
        if name not in self.refs:
            from ..scenarios import find

            try:
                path = find(name, relative_to=self.base_dir)
            except FileNotFoundError as e:
                raise TrajectoryError(f"{where} = {name!r} is invalid: {e}") from None
            from ..plan.pick_scenario import flight_reference, load_pick

            try:
                sc = load_pick(path)
                ref = flight_reference(sc)
            except (ValueError, KeyError) as e:
                raise TrajectoryError(f"{where} = {name!r}: {e}") from None
            self.refs[name] = (ref, sc)
        return self.refs[name][0]


def _segments(raw: Any, where: str, keys: tuple[str, ...], plans: _Plans, planned) -> tuple[list, list]:
    """Parse a segment list; ``keys`` are the end-point keys it may carry (one track per
    key); ``planned(ref) -> {key: (p, v, a)}``. Returns per-key segment lists and the
    planned starts (key -> first sample) of the first segment, if it is planned."""
    if not isinstance(raw, list):
        raise TrajectoryError(f"{where} = {raw!r} is invalid: must be a list of tables")
    per_key: dict[str, list] = {k: [] for k in keys}
    first_planned: dict = {}
    t_prev = 0.0
    for i, seg in enumerate(raw):
        w = f"{where}[{i}]"
        seg = _table(seg, w, _SEG | set(keys))
        t0 = _time(seg["t"], f"{w}.t") if "t" in seg else t_prev
        if t0 < t_prev - 1e-9:
            raise TrajectoryError(f"{w}.t = {t0:g} is invalid: segments overlap (the previous one ends at "
                                  f"{t_prev:g} s)")
        if "plan" in seg:
            bad = sorted(set(seg) - {"t", "plan"})
            if bad:
                raise TrajectoryError(f"{w}.{bad[0]} is invalid with plan: the planned reference gives it")
            ref = plans.get(seg["plan"], f"{w}.plan")
            series = planned(ref, w)
            for k in keys:
                p, v, a = series[k]
                per_key[k].append(planned_segment(t0, ref.t, p, v, a, source=seg["plan"]))
                if i == 0:
                    first_planned[k] = np.asarray(p[0], float)
            t_prev = t0 + float(ref.t[-1] - ref.t[0])
            continue
        if "duration" not in seg:
            raise TrajectoryError(f"{w}.duration is missing (s, > 0)")
        T = _time(seg["duration"], f"{w}.duration", DURATION_MIN)
        prof = seg.get("profile", "min_jerk")
        if prof not in PROFILES:
            raise TrajectoryError(f"{w}.profile = {prof!r} is invalid: must be one of {', '.join(PROFILES)}")
        for k in keys:
            if prof == "hold":
                if k in seg:
                    raise TrajectoryError(f"{w}.{k} is invalid with profile = 'hold': a hold does not move")
                per_key[k].append(Segment(t0, T, "hold"))
            else:
                end = seg.get(k)
                per_key[k].append(Segment(t0, T, prof, end=None if end is None else
                                          _vec(end, f"{w}.{k}", 1 if k == "yaw" else 3)))
        t_prev = t0 + T
    return per_key, first_planned


def _fill_ends(start: np.ndarray, segs: list) -> tuple:
    """A segment without an end point keeps the track's value (a hold with its profile's timing)."""
    out, p = [], start
    for s in segs:
        if s.profile in ("linear", "min_jerk") and s.end is None:
            s = Segment(s.t0, s.duration, s.profile, end=p.copy())
        out.append(s)
        p = s.samples[1][-1] if s.profile == "planned" else (s.end if s.end is not None else p)
    return tuple(out)


def _check_start(start: np.ndarray, planned0: np.ndarray | None, where: str) -> None:
    if planned0 is not None and np.max(np.abs(start - planned0)) > 1e-3:
        raise TrajectoryError(f"{where} = {start.tolist()} is invalid: the first segment is planned and starts at "
                              f"{np.round(planned0, 4).tolist()} (omit the start or make it that)")


def parse_trajectory(raw: Any, arm: str, base_dir: Path | None = None, plans: dict | None = None) -> Trajectory:
    """The ``trajectory`` table of a flight (``arm``: the scenario's arm type; ``base_dir``:
    where plans are found; ``plans``: mission file -> (reference, mission) already planned)."""
    raw = _table({} if raw is None else raw, "trajectory", _TOP)
    settle = _time(raw.get("settle", 0.0), "trajectory.settle", 0.0)
    metrics = raw.get("metrics", "experiment")
    if metrics not in ("experiment", "whole_run"):
        raise TrajectoryError(f"trajectory.metrics = {metrics!r} is invalid: must be 'experiment' or 'whole_run'")
    given = plans
    plans = _Plans(base_dir, given)

    veh = _table(raw.get("vehicle", {}), "trajectory.vehicle", _VEHICLE)
    vsegs, v0 = _segments(veh.get("segments", []), "trajectory.vehicle.segments", ("position", "yaw"), plans,
                          lambda ref, w: {"position": (ref.s_W, ref.s_dot_W, ref.s_ddot_W),
                                          "yaw": (ref.yaw[:, None], np.gradient(ref.yaw, ref.t)[:, None],
                                                  np.zeros((len(ref.t), 1)))})
    p_start = (_vec(veh["position"], "trajectory.vehicle.position") if "position" in veh
               else v0.get("position", np.array(HOVER_W)))
    y_start = (np.array([_num(veh["yaw"], "trajectory.vehicle.yaw", -VALUE_MAX, hi=VALUE_MAX)]) if "yaw" in veh
               else v0.get("yaw", np.zeros(1)))
    _check_start(p_start, v0.get("position"), "trajectory.vehicle.position")
    _check_start(y_start, v0.get("yaw"), "trajectory.vehicle.yaw")

    am = _table(raw.get("arm", {}), "trajectory.arm", _ARM)
    kinds = [k for k in ARM_KINDS if k in am]
    seg_kinds = {k for s in (am.get("segments") or []) if isinstance(s, dict) for k in ARM_KINDS if k in s}
    if len(kinds) > 1 or len(seg_kinds | set(kinds)) > 1:
        raise TrajectoryError(f"trajectory.arm mixes kinds {sorted(seg_kinds | set(kinds))}: one of "
                              f"{', '.join(ARM_KINDS)} per track")
    kind = (kinds or sorted(seg_kinds) or [None])[0]
    if kind is None:
        kind = {"serial": "tool"}.get(arm, "platform")
    if kind not in ARM_ACCEPTS.get(arm, ARM_KINDS):
        field = f"trajectory.arm.{kind}" if kinds else f"trajectory.arm.segments ({kind})"
        what = {"platform": "a Delta platform point in D [m]", "joints": "joint angles [rad]",
                "tool": "a serial-arm tool point in D [m]"}[kind]
        raise TrajectoryError(f"{field} is {what}; arm = {arm!r} takes "
                              f"{' or '.join(ARM_ACCEPTS[arm])}, not {kind}")

    def arm_series(ref, w):
        if kind == "platform" or (kind == "tool" and arm == "serial"):
            # the planned end-effector point in D: the Delta's platform, the serial arm's tool
            return {kind: (ref.p_D, ref.p_D_dot, ref.p_D_ddot)}
        if kind == "joints" and arm == "delta":
            return {kind: (ref.theta, ref.theta_dot, ref.theta_ddot)}
        raise TrajectoryError(f"{w}.plan is invalid for a {kind} track of arm = {arm!r}: the planned reference "
                              "is the Delta's (platform or joints) or its end-effector point (a serial arm's tool)")

    asegs, a0 = _segments(am.get("segments", []), "trajectory.arm.segments", (kind,), plans, arm_series)
    if kind in am:
        a_start = _vec(am[kind], f"trajectory.arm.{kind}")
    elif kind in a0:
        a_start = a0[kind]
    elif kind == "joints":
        raise TrajectoryError("trajectory.arm.joints is missing: a joints track needs its start angles [rad]")
    else:
        a_start = np.array(REST_PLATFORM_D)
    _check_start(a_start, a0.get(kind), f"trajectory.arm.{kind}")
    if "yaw_hint" in am:
        _num(am["yaw_hint"], "trajectory.arm.yaw_hint")

    ff = None
    if "feedforward" in raw:
        fr = _table(raw["feedforward"], "trajectory.feedforward", _FF)
        if "t" not in fr or "torque_B" not in fr:
            raise TrajectoryError("trajectory.feedforward needs t and torque_B (force_B: optional, default 0)")
        if not isinstance(fr["t"], list) or not fr["t"]:
            raise TrajectoryError(f"trajectory.feedforward.t = {fr['t']!r} is invalid: must be a list of times")
        t_ff = [_time(x, "trajectory.feedforward.t") for x in fr["t"]]
        rows = {k: [_vec(r, f"trajectory.feedforward.{k}[{i}]") for i, r in enumerate(fr[k])]
                if isinstance(fr[k], list) else _vec(fr[k], f"trajectory.feedforward.{k}")
                for k in ("torque_B", "force_B") if k in fr}
        try:
            ff = Feedforward(t_ff, np.array(rows["torque_B"]), np.array(rows["force_B"]) if "force_B" in rows else None)
        except ValueError as e:
            raise TrajectoryError(str(e)) from None

    spec = {"settle": settle, "metrics": metrics, "vehicle": veh, "arm": am}
    return Trajectory(feedforward=ff, position=Track(p_start, _fill_ends(p_start, vsegs["position"])),
                      yaw=Track(y_start, _fill_ends(y_start, vsegs["yaw"])),
                      arm=Track(a_start, _fill_ends(a_start, asegs[kind])), arm_kind=kind, settle=settle,
                      planned={k: v for k, v in plans.refs.items() if k in _used(veh, am)}, spec=spec)


def _used(veh: dict, am: dict) -> set:
    return {sg.get("plan") for t in (veh, am) for sg in (t.get("segments") or []) if isinstance(sg, dict)}


def arm_setpoints(traj: Trajectory, arm: str, q: np.ndarray) -> np.ndarray:
    """The arm track's samples ``q`` (N, 3) as the plant's arm setpoint: the Delta's platform
    point in D (joints: forward kinematics), the serial arm's joint angles (tool: its inverse
    kinematics, the plant's arm)."""
    kind = traj.arm_kind
    if arm == "delta" and kind == "joints":
        from .. import DeltaGeometry, delta

        return delta.forward_kinematics(DeltaGeometry(), q)
    if arm == "serial" and kind == "tool":
        from .. import SerialArm, serial

        hint = float(traj.spec.get("arm", {}).get("yaw_hint", 0.0))
        return serial.inverse_kinematics(SerialArm(), q, yaw_hint=hint)
    return np.asarray(q, float)


def check_reach(traj: Trajectory, arm: str, t: np.ndarray, q: np.ndarray) -> None:
    """Every sampled arm setpoint is reachable (the Delta's IK with its joint and passive
    limits, the serial arm's IK), else TrajectoryError naming the first time and point:
    an unreachable setpoint would leave the controller holding its last command."""
    if arm == "delta" and traj.arm_kind == "platform":
        from .. import DeltaGeometry, delta

        bad = np.isnan(delta.inverse_kinematics(DeltaGeometry(), q, strict=False)).any(axis=1)
    elif arm == "serial" and traj.arm_kind == "tool":
        from .. import SerialArm, serial

        bad = np.isnan(serial.inverse_kinematics(SerialArm(), q, strict=False)).any(axis=1)
    else:
        return
    if bad.any():
        k = int(np.argmax(bad))
        raise TrajectoryError(f"trajectory.arm: the {traj.arm_kind} point {np.round(q[k], 4).tolist()} at t = "
                              f"{t[k]:g} s (experiment time) is outside the arm's workspace (joint and passive "
                              f"limits included)")


def setpoint_table(traj: Trajectory, arm: str, period: float, duration: float) -> np.ndarray:
    """The plant's setpoint table (K, 14): sim time t = experiment time + settle, position,
    velocity, yaw, arm setpoint, acceleration; with a ``trajectory.feedforward`` table
    (K, 20): + its torque_B, force_B (at its own rows too); sampled at :meth:`Trajectory.sample_times`
    (``period``: the radio's send period, so the plant's linear interpolation between rows
    is the trajectory at every send) up to ``duration`` of experiment time."""
    t = traj.sample_times(period, duration)
    s = traj.sample(t)
    check_reach(traj, arm, t, s["arm"])
    cols = [t + traj.settle, s["position"], s["velocity"], s["yaw"], arm_setpoints(traj, arm, s["arm"]),
            s["acceleration"]]
    if traj.feedforward is not None:
        cols += list(traj.feedforward.sample(t))
    return np.column_stack(cols)


__all__ = ["parse_trajectory", "setpoint_table", "arm_setpoints", "TrajectoryError", "REST_PLATFORM_D", "HOVER_W"]
