"""The pick-and-place mission (``scenarios/missions/pick_place.toml``) planned leg by leg
and stitched into one flight reference.

World frame W (z up), SI. The vehicle stands on the floor at ``mission.start_xy`` (its
centre of mass ``vehicle.gear_height`` above the floor) and flies eleven legs:

    takeoff, approach, descend, grasp, lift, carry, lower, place, retreat, transit, land

``approach`` (to a point ``legs.clearance`` above the object on shelf A), ``carry`` (to
that height above the place point on shelf B, past the obstacle) and ``transit`` (to
cruise height over the landing spot) are planned by the Chapter 5 planner
(:func:`deltaquad.plan.planner.plan`: moving-mass energy weights, the Delta's joint and
passive-joint limits, the obstacle potential of sec. 5.5 (ii) on every box, the
configuration task back to the arm's rest pose). Its body box is the rotor box of the
shelf pick grown downward to the lowest point of the arm (``vehicle.reach_below``: the
platform, the pad and, while carried, the object), so the potentials keep the rotors and
the arm clear. The other legs are straight vertical minimum-jerk moves of the vehicle with
the arm still (``takeoff``/``land`` from and to the floor, ``descend``/``lift`` and
``lower``/``retreat`` the last ``legs.clearance`` to and from the shelves), or holds
(``grasp``, ``place``: the gripper on, off). With ``legs.lift_s`` the lift takes exactly that
long, outside the smoothing (:func:`_timed_lift`): a short one pulls the held object off the
pad harder than its weight.

The legs' joint-space samples q = (s, θ) are concatenated every ``settings.dt`` and smoothed
as one by :func:`deltaquad.plan.retime.retime` (two moving averages T1, T2): the reference is
smooth in position, velocity and acceleration across the joins. A sample stationary in q
over [i0, i1] is stationary in the reference over [i0 + n1 + n2 − 2, i1] (+ the lead), which
gives each leg's window in reference time: the grasp and place windows are the stationary
parts of their holds.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import deltaquad as dq

from ..trajectory import min_jerk
from .delta_arm import DeltaArm
from .mission import ConfigurationTask, JointLimitPotential, Mission, ObstacleAvoidance, PositionTask, Settings
from .obstacle import Box
from .planner import PlanResult, plan
from .retime import FlightReference, retime
from .scenario import built, check_sections
from .validate import PICK_PLACE, MissionError, check_values
from .weights import MovingMassWeights

LEGS = ("takeoff", "approach", "descend", "grasp", "lift", "carry", "lower", "place", "retreat", "transit", "land")
PLANNED_LEGS = ("approach", "carry", "transit")

# the mission's own sections and their keys: the schema's (validate.PICK_PLACE, every field
# with its kind and range), and the flight's tables, checked by deltaquad.sim.scenario
_KEYS = {**{section: set(keys) for section, keys in PICK_PLACE.items()}, "flight": None}
_REQUIRED = sorted(set(_KEYS) - {"flight"})


@dataclass(frozen=True, eq=False)
class Leg:
    """One leg in reference time [s]: ``t0``..``t1`` the whole leg, ``still`` the part
    where the reference is at rest (None for a moving leg)."""

    name: str
    t0: float
    t1: float
    still: tuple[float, float] | None = None


@dataclass(frozen=True, eq=False)
class PickPlace:
    """The mission as read from its file (SI, W frame)."""

    name: str
    title: str
    arm: DeltaArm
    quad: dq.QuadParams
    theta_rest: np.ndarray
    start: np.ndarray          # CoM on the floor at take-off
    land: np.ndarray           # CoM on the floor after landing
    cruise_height: float
    shelf_a: Box
    shelf_b: Box
    obstacle: Box
    extent_below: np.ndarray   # rotor box below / above the CoM (3,) m
    extent_above: np.ndarray
    reach_below: float         # the arm's lowest point (and the object's, carried) below the CoM, m
    gear_height: float
    object_size: np.ndarray
    object_mass: float
    object_start: np.ndarray   # the object's centre resting on shelf A, where the plan expects it
    object_actual: np.ndarray  # where it really stands (object_start + object.displacement)
    place_target: np.ndarray   # its centre resting on shelf B
    place_tolerance: float
    gripper: dict
    legs: dict
    planner: dict
    smoothing_s: tuple[float, float]
    flight: dict

    @property
    def boxes(self) -> tuple[tuple[str, np.ndarray, np.ndarray], ...]:
        """(name, lo, hi) of the scene's static boxes."""
        return tuple((b.name, b.center - b.half, b.center + b.half) for b in (self.shelf_a, self.shelf_b,
                                                                          self.obstacle))

    @property
    def grasp_point(self) -> np.ndarray:
        """End-effector (the pad's face) at the grasp: ``legs.gap`` above the object's
        top-face centre (the pad draws the object up across the gap: a pad pressed onto an
        object that stands on a shelf would push the vehicle up through the stiff arm)."""
        return self.object_start + [0.0, 0.0, self.object_size[2] / 2 + self.legs["gap"]]

    @property
    def place_point(self) -> np.ndarray:
        """End-effector at the place, over the target: the pad stops ``legs.gap + legs.drop``
        above the top of the object at rest on shelf B (the held object hangs about
        ``legs.gap`` below the pad: it drops about ``legs.drop`` at the release)."""
        return self.place_target + [0.0, 0.0, self.object_size[2] / 2 + self.legs["gap"] + self.legs["drop"]]


@dataclass(frozen=True, eq=False)
class MissionPlan:
    """The stitched reference, its legs, the planner's verdict per planned leg and the
    gripper's commands (reference time [s]: on at ``grasp_on``, off at ``release``)."""

    mission: PickPlace
    reference: FlightReference
    legs: tuple[Leg, ...]
    plans: dict
    grasp_on: float
    release: float

    def leg_at(self, t: float) -> str:
        """The leg flown at reference time t (the last one after the end)."""
        for leg in self.legs:
            if t < leg.t1:
                return leg.name
        return self.legs[-1].name

    def leg(self, name: str) -> Leg:
        return next(g for g in self.legs if g.name == name)


def _box(lo, hi, name: str) -> Box:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(lo < hi):
        raise ValueError(f"{name}.min = {lo.tolist()}, {name}.max = {hi.tolist()} m must be (3,) with min < max")
    return Box(center=0.5 * (lo + hi), half=0.5 * (hi - lo), name=name)


def _pos(table: dict, key: str, where: str) -> float:
    try:
        v = float(table[key])
    except (TypeError, ValueError):
        raise ValueError(f"{where}.{key} = {table[key]!r} is invalid: must be a number > 0") from None
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{where}.{key} = {v!r} is invalid: must be finite and > 0")
    return v


def _on_top(box: Box, cxy, size, where: str) -> np.ndarray:
    cxy = np.asarray(cxy, float)
    lo, hi = box.center - box.half, box.center + box.half
    if cxy.shape != (2,) or np.any(cxy - size[:2] / 2 < lo[:2]) or np.any(cxy + size[:2] / 2 > hi[:2]):
        raise ValueError(f"{where} = {cxy.tolist()} m with the object's size {size[:2].tolist()} must stand on "
                         f"{box.name}'s top [{lo[:2].tolist()}, {hi[:2].tolist()}]")
    return np.array([cxy[0], cxy[1], hi[2] + size[2] / 2])


def pick_place_from_dict(data: dict, source: str = "<dict>") -> PickPlace:
    """Read a pick-and-place mission from parsed TOML. Bad input raises
    :class:`~deltaquad.plan.validate.MissionError` (a ValueError) naming the file and the
    field: unknown sections and keys first, then every value of the mission's own sections
    against :data:`~deltaquad.plan.validate.PICK_PLACE` (its kind and range), then the checks
    across fields (a box's min below its max, the object on its shelf, ...), then the
    ``[flight]`` tables as the flight scenario reads them
    (:func:`deltaquad.sim.mission_flight.check_flight`: ``[flight].key``, the value, the limit)."""
    mission = {k: v for k, v in data.items() if k != "flight"}
    check_sections(mission, source, {k: v for k, v in _KEYS.items() if v is not None}, _REQUIRED)
    check_values(mission, source, PICK_PLACE)
    flight = data.get("flight", {})
    if not isinstance(flight, dict):
        raise MissionError(f"{source}: flight = {flight!r} is invalid: must be a table of flight fields")
    mp = built(source, _pick_place, data, flight)
    from ..sim.mission_flight import check_flight

    # the [flight] tables as the flight will read them, the object as its payload (its events
    # come with the plan)
    check_flight(flight, source, {"mass": mp.object_mass, "attached": False,
                                  "position": [float(v) for v in mp.object_actual]})
    return mp


def _pick_place(data: dict, flight: dict) -> PickPlace:
    from .pick_scenario import _masses

    quad = dq.QuadParams()
    g = dq.DeltaGeometry()
    arm = DeltaArm(g, quad.delta_mount_B, _masses(data["arm"]["masses"]))
    mi, ve = data["mission"], data["vehicle"]
    rest = np.asarray(mi["rest_platform_D"], float)
    theta_rest = dq.delta.inverse_kinematics(g, rest)
    radius, up, down, reach, gear = (_pos(ve, k, "vehicle") for k in
                                     ("rotor_disc_radius", "extent_above", "extent_below", "reach_below",
                                      "gear_height"))
    e_xy = float(np.abs(quad.rotor_positions()[:, :2]).max()) + radius
    size = np.asarray(data["object"]["size"], float)
    if size.shape != (3,) or not np.all(size > 0):
        raise ValueError(f"object.size = {size.tolist()} m must be three values > 0")
    mass = _pos(data["object"], "mass", "object")
    low = -(quad.delta_mount_B[2] + rest[2])  # the platform's depth below the CoM at rest
    if reach < low + size[2]:
        raise ValueError(f"vehicle.reach_below = {reach} m is invalid: the platform at rest ({low:.3f} m below the "
                         f"CoM) and the carried object ({size[2]} m) reach {low + size[2]:.3f} m")
    if gear <= low:
        raise ValueError(f"vehicle.gear_height = {gear} m is invalid: must exceed the platform's depth {low:.3f} m "
                         "below the CoM (the arm stands clear of the floor)")
    sa = _box(data["shelf_a"]["min"], data["shelf_a"]["max"], "shelf_a")
    sb = _box(data["shelf_b"]["min"], data["shelf_b"]["max"], "shelf_b")
    ob = _box(data["obstacle"]["min"], data["obstacle"]["max"], "obstacle")
    obj0 = _on_top(sa, data["object"]["center_xy"], size, "object.center_xy")
    disp = np.asarray(data["object"].get("displacement", [0.0, 0.0]), float)
    if disp.shape != (2,) or not np.all(np.isfinite(disp)):
        raise ValueError(f"object.displacement = {disp.tolist()} m must be two finite values")
    obj_real = _on_top(sa, obj0[:2] + disp, size, "object.center_xy + object.displacement")
    target = _on_top(sb, data["place"]["center_xy"], size, "place.center_xy")
    start_xy, land_xy = (np.asarray(mi[k], float) for k in ("start_xy", "land_xy"))
    for k, v in (("start_xy", start_xy), ("land_xy", land_xy)):
        if v.shape != (2,):
            raise ValueError(f"mission.{k} = {v.tolist()} must be two values (m)")
    cruise = _pos(mi, "cruise_height", "mission")
    if cruise <= gear:
        raise ValueError(f"mission.cruise_height = {cruise} m must exceed vehicle.gear_height = {gear} m")
    legs = {k: _pos(data["legs"], k, "legs") for k in _KEYS["legs"] if k in data["legs"]}
    if "lift_s" in legs and legs["lift_s"] < 2 * float(data["settings"]["dt"]):
        raise ValueError(f"legs.lift_s = {legs['lift_s']} s is invalid: must be at least two reference samples "
                         f"(2 settings.dt = {2 * float(data['settings']['dt']):g} s)")
    if legs["gap"] >= float(data["gripper"]["reach"]):
        raise ValueError(f"legs.gap = {legs['gap']} m is invalid: must be below gripper.reach = "
                         f"{data['gripper']['reach']} m (the pad attracts only within its reach)")
    gr = dict(data["gripper"])
    from ..sim.mjcf import Gripper

    Gripper(**{k: float(v) for k, v in gr.items()})  # its checks name a bad value
    t1, t2 = (float(v) for v in data["retime"]["smoothing_s"])
    return PickPlace(
        name=str(mi["name"]), title=str(mi["title"]), arm=arm, quad=quad, theta_rest=theta_rest,
        start=np.array([*start_xy, gear]), land=np.array([*land_xy, gear]), cruise_height=cruise,
        shelf_a=sa, shelf_b=sb, obstacle=ob, extent_below=np.array([e_xy, e_xy, down]),
        extent_above=np.array([e_xy, e_xy, up]), reach_below=reach, gear_height=gear, object_size=size,
        object_mass=mass, object_start=obj0, object_actual=obj_real, place_target=target,
        place_tolerance=_pos(data["place"], "tolerance", "place"), gripper=gr, legs=legs,
        planner={k: data[k] for k in ("position", "configuration", "joint_limits", "passive_limits", "avoidance",
                                      "settings")},
        smoothing_s=(t1, t2), flight=flight,
    )


def load_pick_place(path: str | Path) -> PickPlace:
    """Read a pick-and-place mission file (a path or a shipped name, its ``base`` chain merged)."""
    from ..scenarios import find, read

    path = find(path)
    return pick_place_from_dict(read(path), str(path))


def _zones(mp: PickPlace, below: float) -> tuple[Box, ...]:
    """Every box grown by the body box (rotors above, the arm ``below`` m under the CoM) and
    the margin: the CoM outside a zone keeps the vehicle that far from the box."""
    m = float(mp.planner["avoidance"]["margin"])
    e_dn = np.array([mp.extent_below[0], mp.extent_below[1], below])
    out = []
    for b in (mp.shelf_a, mp.shelf_b, mp.obstacle):
        lo, hi = b.center - b.half - mp.extent_above - m, b.center + b.half + e_dn + m
        out.append(_box(lo, hi, f"{b.name}_zone"))
    return tuple(out)


def _plan_leg(mp: PickPlace, name: str, s0: np.ndarray, th0: np.ndarray, goal: np.ndarray,
              below: float) -> PlanResult:
    p = mp.planner
    po, co, se, av = p["position"], p["configuration"], p["settings"], p["avoidance"]
    obst = tuple(ObstacleAvoidance(z, **{k: float(av[k]) for k in ("influence", "weight", "repel_gain",
                                                                      "rate_limit")}) for z in _zones(mp, below))
    mission = Mission(
        arm=mp.arm, body_start=s0, joints_start=th0, position=PositionTask(goal=goal, **po),
        actuation=MovingMassWeights(mp.arm, mp.quad.mass),
        configuration=ConfigurationTask(target=mp.theta_rest, gain=co["gain"],
                                        rate_limit=np.deg2rad(co["rate_limit_deg"]), weight=co["weight"],
                                        tolerance=np.deg2rad(co["tolerance_deg"])),
        joint_limits=JointLimitPotential(buffer=np.deg2rad(p["joint_limits"]["buffer_deg"]),
                                         weight=p["joint_limits"]["weight"]),
        arm_limits=JointLimitPotential(buffer=np.deg2rad(p["passive_limits"]["buffer_deg"]),
                                       weight=p["passive_limits"]["weight"]),
        obstacles=obst,
        settings=Settings(dt=se["dt"], t_max=se["t_max"], damping=se["damping"],
                          rate_max=np.asarray(se["rate_max"], float)),
        name=f"{mp.name}:{name}", title=name)
    r = plan(mission)
    if r.status == "infeasible":
        raise ValueError(f"mission {mp.name}: leg {name} cannot be planned: {r.reason}")
    return r


def _vertical(s0: np.ndarray, th: np.ndarray, dz: float, speed: float, dt: float) -> np.ndarray:
    """A minimum-jerk vertical move of the CoM by dz [m], peak speed <= speed [m/s]: q (K, 6)."""
    T = max(1.875 * abs(dz) / speed, 2 * dt)
    n = int(np.ceil(T / dt))
    s, _, _ = min_jerk(s0, s0 + np.array([0.0, 0.0, dz]), float(n), np.arange(1, n + 1))  # n samples over n steps
    return np.hstack([s, np.repeat(th[None, :], n, axis=0)])


def _timed_lift(ref: FlightReference, t0: float, T: float, dz: float) -> FlightReference:
    """The reference with a minimum-jerk rise of the vehicle by dz over [t0, t0 + T] added
    to it, held after: the lift of ``legs.lift_s``, unsmoothed (peak acceleration 5.77 dz / T²).
    The stitched samples hold still over that window and carry the later legs dz lower, and
    the causal smoothing keeps the window at rest (the grasp's hold before it is longer than
    the smoothing), so the sum is the plan's path, smooth in position, velocity and acceleration."""
    import dataclasses

    z, zd, zdd = (c[:, 0] for c in min_jerk(0.0, dz, T, ref.t - t0))
    up = lambda a, v: a + np.outer(v, [0.0, 0.0, 1.0])  # noqa: E731
    return dataclasses.replace(ref, s_W=up(ref.s_W, z), s_dot_W=up(ref.s_dot_W, zd), s_ddot_W=up(ref.s_ddot_W, zdd),
                               x_W=up(ref.x_W, z))


def _hold(q: np.ndarray, seconds: float, dt: float) -> np.ndarray:
    return np.repeat(q[None, :], max(1, int(round(seconds / dt))), axis=0)


def plan_pick_place(mp: PickPlace) -> MissionPlan:
    """Plan every leg and stitch them into one reference (module doc)."""
    dt = float(mp.planner["settings"]["dt"])
    lg = mp.legs
    v = lg["speed"]
    mount = mp.arm.mount_B
    rest_D = mp.arm.position(mp.theta_rest) - mount
    empty_below = mp.reach_below - mp.object_size[2]  # the arm alone
    pieces: list[tuple[str, np.ndarray]] = []
    plans: dict[str, PlanResult] = {}
    q = np.concatenate([mp.start, mp.theta_rest])

    def add(name: str, block: np.ndarray) -> None:
        nonlocal q
        pieces.append((name, block))
        q = block[-1].copy()

    def ee(qq: np.ndarray) -> np.ndarray:
        return qq[:3] + mp.arm.position(qq[3:])

    def planned(name: str, goal: np.ndarray, below: float) -> None:
        r = _plan_leg(mp, name, q[:3], q[3:], goal, below)
        plans[name] = r
        add(name, r.q[1:])

    add("takeoff", _vertical(q[:3], q[3:], mp.cruise_height - q[2], v, dt))
    up = np.array([0.0, 0.0, lg["clearance"]])
    planned("approach", mp.grasp_point + up, empty_below)
    add("descend", _vertical(q[:3], q[3:], mp.grasp_point[2] - ee(q)[2], v, dt))
    add("grasp", _hold(q, lg["grasp_s"], dt))
    lift_s = lg.get("lift_s")
    if lift_s is None:
        add("lift", _vertical(q[:3], q[3:], lg["clearance"], v, dt))
    else:  # a rest in the stitched samples; its rise is added after the smoothing (_timed_lift)
        add("lift", _hold(q, lift_s, dt))
        q = q + np.r_[up, 0.0, 0.0, 0.0]
    planned("carry", mp.place_point + up, mp.reach_below)
    add("lower", _vertical(q[:3], q[3:], mp.place_point[2] - ee(q)[2], v, dt))
    add("place", _hold(q, lg["place_s"], dt))
    add("retreat", _vertical(q[:3], q[3:], lg["clearance"], v, dt))
    hover = np.array([mp.land[0], mp.land[1], mp.cruise_height])
    planned("transit", hover + mount + rest_D, empty_below)
    land = _vertical(q[:3], q[3:], mp.land[2] - q[2], v, dt)
    add("land", np.vstack([land, _hold(land[-1], lg["land_s"], dt)]))

    if lift_s is not None:  # the legs after the timed lift, stitched without its rise
        k = [n for n, _ in pieces].index("lift")
        pieces = pieces[:k + 1] + [(n, b - np.r_[up, 0.0, 0.0, 0.0]) for n, b in pieces[k + 1:]]
    qs = np.vstack([np.concatenate([mp.start, mp.theta_rest])[None, :]] + [b for _, b in pieces])
    t1, t2 = mp.smoothing_s
    rate_max = np.asarray(mp.planner["settings"]["rate_max"], float)
    lead = 0.1
    ref = retime(qs, dt, mp.arm, rate_max, (t1, t2), hold_s=0.0, lead_s=lead)
    if lift_s is not None:
        i0 = 1 + sum(len(b) for n, b in pieces[:[n for n, _ in pieces].index("lift")])
        ref = _timed_lift(ref, lead + i0 * dt, len(pieces[[n for n, _ in pieces].index("lift")][1]) * dt,
                          lg["clearance"])
    n1, n2 = int(round(t1 / dt)), int(round(t2 / dt))
    delay = (n1 + n2 - 2) * dt
    legs, i = [], 1
    for name, block in pieces:
        i0, i1 = i, i + len(block)
        a, b = lead + i0 * dt, lead + i1 * dt
        still = None
        if name in ("grasp", "place"):
            still = (a + delay, b - 2 * dt)  # the central differences at its end see the next leg
            if still[0] >= still[1]:
                raise ValueError(f"legs.{name}_s = {lg[name + '_s']} s is invalid: must exceed the smoothing "
                                 f"{t1 + t2:g} s (retime.smoothing_s) to leave the {name} at rest")
        legs.append(Leg(name, a + 0.5 * delay, b + 0.5 * delay, still))
        if name == "lift" and lift_s is not None:
            # the timed lift moves over exactly [a, b] (_timed_lift); the carry's smoothed start follows
            legs[-2] = Leg(legs[-2].name, legs[-2].t0, a, legs[-2].still)
            legs[-1] = Leg(name, a, b + 0.5 * delay)
        i = i1
    legs[0] = Leg(legs[0].name, 0.0, legs[0].t1)
    legs[-1] = Leg(legs[-1].name, legs[-1].t0, float(ref.t[-1]))
    grasp, place = legs[LEGS.index("grasp")], legs[LEGS.index("place")]
    release = place.still[0] + lg["release_after_s"]
    if release >= place.still[1]:
        raise ValueError(f"legs.release_after_s = {lg['release_after_s']} s is invalid: the release must fall in "
                         f"the place's rest ({place.still[1] - place.still[0]:.2f} s)")
    return MissionPlan(mission=mp, reference=ref, legs=tuple(legs), plans=plans, grasp_on=grasp.still[0],
                       release=release)


__all__ = ["LEGS", "PLANNED_LEGS", "Leg", "PickPlace", "MissionPlan", "pick_place_from_dict", "load_pick_place",
           "plan_pick_place"]
