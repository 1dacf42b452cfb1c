"""Reference trajectories: piecewise motion primitives sampled as position, velocity and
acceleration.

A :class:`Track` is a start value and segments in time order, each one of

* ``hold``: stay at the current value for ``duration`` s;
* ``linear``: constant velocity from the current value to ``end`` over ``duration``
  (v = d/T inside, a = 0; the velocity steps at the ends, the position is continuous);
* ``min_jerk``: the minimum-jerk quintic from the current value to ``end`` (Flash and
  Hogan): p = p0 + d·s(τ), s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = (t − t0)/T; v = d·s'(τ)/T,
  a = d·s''(τ)/T², with s' = 30τ² − 60τ³ + 30τ⁴ and s'' = 60τ − 180τ² + 120τ³. Position,
  velocity and acceleration are exact at both ends (v = a = 0 there);
* ``planned``: samples (t, p, v, a) of a planned reference (the Chapter 5 planner's
  retimed output), linearly interpolated between its samples and exact at them.

Times are experiment time (t = 0 after the scenario's settle hover). Each segment starts
at its ``t0`` (by default where the previous one ends); between segments and after the
last the track holds its value with zero velocity and acceleration; before the first it
holds the start value. A segment starts where the track is at its ``t0``, so a track is
continuous in position by construction.

:class:`Trajectory` bundles the vehicle's tracks (world position, yaw) and the arm's track
with its KIND: ``platform`` (Delta platform centre in D, m), ``joints`` (actuated joint
angles, rad) or ``tool`` (the serial arm's tool point in D, m). :meth:`Trajectory.sample`
evaluates every track at once, vectorised over times.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

PROFILES = ("hold", "linear", "min_jerk")
ARM_KINDS = ("platform", "joints", "tool")
#: The arm kinds each arm type accepts, and what its setpoint carries.
ARM_ACCEPTS = {"delta": ("platform", "joints"), "serial": ("joints", "tool"), "none": ARM_KINDS}


def min_jerk(p0, p1, duration: float, t):
    """The minimum-jerk move from ``p0`` to ``p1`` over ``duration`` s at times ``t``
    (relative to its start): p, v, a, each (N, n). Before the start: p0 at rest; after the
    end: p1 at rest."""
    p0, p1 = np.atleast_1d(np.asarray(p0, float)), np.atleast_1d(np.asarray(p1, float))
    t = np.atleast_1d(np.asarray(t, float))
    tau = np.clip(t / duration, 0.0, 1.0)[:, None]
    inside = ((t >= 0.0) & (t <= duration))[:, None]
    d = p1 - p0
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    sd = np.where(inside, 30.0 * tau**2 * (1.0 - tau) ** 2 / duration, 0.0)
    sdd = np.where(inside, 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration**2, 0.0)
    return p0 + s * d, sd * d, sdd * d


@dataclass(frozen=True, eq=False)
class Segment:
    """One piece of a track: ``profile`` from the track's value at ``t0`` to ``end`` over
    ``duration`` s; ``planned``: the samples ``samples = (t, p, v, a)`` (t relative to t0)."""

    t0: float
    duration: float
    profile: str
    end: np.ndarray | None = None
    samples: tuple | None = None
    source: str = ""

    @property
    def t1(self) -> float:
        return self.t0 + self.duration


@dataclass(frozen=True, eq=False)
class Track:
    """``start`` (n,) and the segments in time order (non-overlapping)."""

    start: np.ndarray
    segments: tuple = ()

    @property
    def end_time(self) -> float:
        return self.segments[-1].t1 if self.segments else 0.0

    def knots(self) -> list[tuple[float, float, bool]]:
        """(t0, t1, moving) of every segment."""
        return [(s.t0, s.t1, s.profile != "hold") for s in self.segments]

    def values_at_starts(self) -> list[np.ndarray]:
        """The track's value at the start of each segment (the previous segment's end)."""
        out, p = [], np.asarray(self.start, float)
        for s in self.segments:
            out.append(p)
            p = _segment_end(s, p)
        return out

    def final(self) -> np.ndarray:
        p = np.asarray(self.start, float)
        for s in self.segments:
            p = _segment_end(s, p)
        return p

    def sample(self, t):
        """p, v, a at experiment times ``t``: each (N, n)."""
        t = np.atleast_1d(np.asarray(t, float))
        n = len(self.start)
        p = np.tile(np.asarray(self.start, float), (len(t), 1))
        v, a = np.zeros_like(p), np.zeros_like(p)
        for seg, p0 in zip(self.segments, self.values_at_starts()):
            m = t >= seg.t0
            if not m.any():
                continue
            tau = t[m] - seg.t0
            if seg.profile == "hold":
                pp, vv, aa = np.tile(p0, (len(tau), 1)), np.zeros((len(tau), n)), np.zeros((len(tau), n))
            elif seg.profile == "linear":
                f = np.clip(tau / seg.duration, 0.0, 1.0)[:, None]
                inside = (tau <= seg.duration)[:, None]
                pp = p0 + f * (seg.end - p0)
                vv = np.where(inside, (seg.end - p0) / seg.duration, 0.0)
                aa = np.zeros_like(pp)
            elif seg.profile == "min_jerk":
                pp, vv, aa = min_jerk(p0, seg.end, seg.duration, tau)
            else:  # planned
                ts, ps, vs, as_ = seg.samples
                pp = _interp(tau, ts, ps)
                inside = (tau <= ts[-1])[:, None]
                vv = np.where(inside, _interp(tau, ts, vs), 0.0)
                aa = np.where(inside, _interp(tau, ts, as_), 0.0)
            p[m], v[m], a[m] = pp, vv, aa
        return p, v, a


def _interp(t, ts, ys) -> np.ndarray:
    return np.column_stack([np.interp(t, ts, ys[:, i]) for i in range(ys.shape[1])])


def _segment_end(s: Segment, p0: np.ndarray) -> np.ndarray:
    if s.profile == "hold":
        return p0
    if s.profile == "planned":
        return np.asarray(s.samples[1][-1], float)
    return np.asarray(s.end, float)


def planned_segment(t0: float, t, p, v, a, source: str = "") -> Segment:
    """A segment of planned samples (``t`` from 0, strictly increasing; p, v, a (N, n))."""
    t = np.asarray(t, float) - float(np.asarray(t, float)[0])
    ps = [np.asarray(x, float).reshape(len(t), -1) for x in (p, v, a)]
    if len(t) < 2 or np.any(np.diff(t) <= 0):
        raise ValueError(f"planned reference {source!r}: needs at least two samples at increasing times")
    return Segment(float(t0), float(t[-1]), "planned", samples=(t, *ps), source=source)


@dataclass(frozen=True, eq=False)
class Feedforward:
    """A table of feedforward wrenches on the airframe, sent with the setpoints: at
    experiment times ``t`` (N,), strictly increasing, the torque ``torque_B`` (N, 3) [N m]
    and force ``force_B`` (N, 3) [N], in B; linear between rows, held before the first and
    after the last. They reach the controller as ``Setpoints::torque_ff_B`` / ``force_ff_B``
    (added to its commands; the thesis 6.5 oracle runs use it)."""

    t: np.ndarray
    torque_B: np.ndarray
    force_B: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.t, float).reshape(-1)
        tq = np.asarray(self.torque_B, float)
        fc = np.zeros((len(t), 3)) if self.force_B is None else np.asarray(self.force_B, float)
        if len(t) < 1 or np.any(np.diff(t) <= 0):
            raise ValueError(f"trajectory.feedforward.t = {t.tolist()[:4]}... is invalid: must be a non-empty list "
                             "of strictly increasing times")
        for name, v in (("torque_B", tq), ("force_B", fc)):
            if v.shape != (len(t), 3) or not np.isfinite(v).all():
                raise ValueError(f"trajectory.feedforward.{name} has shape {v.shape}: must be {len(t)} rows of 3 "
                                 "finite numbers (one per time t)")
        if not np.isfinite(t).all():
            raise ValueError("trajectory.feedforward.t is invalid: must be finite numbers")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "torque_B", tq)
        object.__setattr__(self, "force_B", fc)

    def sample(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(torque_B, force_B), each (N, 3), at experiment times ``t``."""
        t = np.atleast_1d(np.asarray(t, float))
        return tuple(np.column_stack([np.interp(t, self.t, v[:, k]) for k in range(3)])
                     for v in (self.torque_B, self.force_B))


@dataclass(frozen=True, eq=False)
class Trajectory:
    """The reference of one flight, in experiment time, and the ``settle`` hover before it."""

    position: Track                 # quad CoM in W, m
    yaw: Track                      # heading, rad (one component)
    arm: Track                      # the arm's track, in ``arm_kind`` units
    arm_kind: str = "platform"
    settle: float = 0.0
    planned: dict = field(default_factory=dict)   # mission file -> (its planned reference, the mission)
    spec: dict = field(default_factory=dict)      # the description it was built from (plain data, for logs)
    feedforward: Feedforward | None = None        # wrenches sent with the setpoints (none: zero)

    @property
    def end_time(self) -> float:
        """Experiment time at which the last track comes to rest."""
        return max(self.position.end_time, self.yaw.end_time, self.arm.end_time)

    def sample_times(self, period: float, t_end: float | None = None) -> np.ndarray:
        """Experiment times at which the setpoint table is sampled: ``-settle`` (the
        simulation's start), every segment's ends, and every ``period`` inside moving
        segments (``period`` divides each segment into whole steps, rounded), rounded to
        1 µs. Sent at those times the plant's linear interpolation between the samples is
        the trajectory itself."""
        ts = [-self.settle, 0.0]
        for tr in (self.position, self.yaw, self.arm):
            for t0, t1, moving in tr.knots():
                n = max(1, int(round((t1 - t0) / period))) if moving else 1
                ts.extend(t0 + (t1 - t0) * np.arange(n + 1) / n)
        if self.feedforward is not None:  # its rows too: the plant's interpolation is the table itself
            ts.extend(self.feedforward.t[self.feedforward.t > -self.settle])
        ts = np.unique(np.round(np.asarray(ts, float), 6))
        if t_end is not None:
            ts = ts[ts <= t_end + 1e-9]
        return ts

    def sample(self, t):
        """Every track at experiment times ``t``: dict of (N, n) arrays ``position``,
        ``velocity``, ``acceleration`` (W), ``yaw`` (N,), ``arm`` (N, 3, in ``arm_kind``),
        ``arm_velocity``, ``arm_acceleration``."""
        p, v, a = self.position.sample(t)
        y, _, _ = self.yaw.sample(t)
        q, qd, qdd = self.arm.sample(t)
        return {"position": p, "velocity": v, "acceleration": a, "yaw": y[:, 0], "arm": q,
                "arm_velocity": qd, "arm_acceleration": qdd}


__all__ = ["PROFILES", "ARM_KINDS", "ARM_ACCEPTS", "min_jerk", "Segment", "Track", "planned_segment", "Feedforward",
           "Trajectory"]
