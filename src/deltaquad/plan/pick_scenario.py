"""The 3-D shelf pick (``scenarios/pick_shelf.toml``) as a planner mission.

World frame W (z up), SI. The quad's collision volume is an axis-aligned box
around its centre of mass, [s − e_below, s + e_above] per axis, with the
horizontal extent e_xy = max rotor-hub offset (``QuadParams.rotor_positions``)
+ rotor disc radius and the vertical extents written in the file. A box of
that shape overlaps the shelf box [lo, hi] iff the CoM is inside the
Minkowski box [lo − e_above, hi + e_below]; so

    gap(s)  = signed distance of s to [lo − e_above, hi + e_below]   [m]

is the exact box-to-box gap (> 0: apart). The planner keeps the CoM out of the
*clearance zone* [lo − e_above − margin, hi + e_below + margin] (sec. 5.5 (ii)
on a :class:`~deltaquad.plan.obstacle.Box`); outside it, gap ≥ margin.
The end-effector goal is the centre of the object's top face.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import deltaquad as dq

from ..scenarios import find
from .delta_arm import DeltaArm
from .mission import (
    ConfigurationTask,
    JointLimitPotential,
    Mission,
    ObstacleAvoidance,
    PositionTask,
    Settings,
)
from .obstacle import Box
from .planner import PlanResult, plan
from .retime import FlightReference, retime
from .scenario import built, check_sections
from .validate import PICK, check_values
from .weights import MovingMassWeights

#: The shipped mission (:func:`deltaquad.scenarios.find`).
SCENARIO = find("pick_shelf.toml")

_KEYS = {
    "mission": {"name", "title", "body_start", "rest_platform_D"},
    "vehicle": {"rotor_disc_radius", "extent_above", "extent_below"},
    "arm": {"masses"},
    "shelf": {"min", "max", "margin"},
    "object": {"center_xy", "size", "mass"},
    "position": {"gain", "speed_limit", "weight", "tolerance"},
    "configuration": {"gain", "rate_limit_deg", "weight", "tolerance_deg"},
    "joint_limits": {"buffer_deg", "weight"},
    "passive_limits": {"buffer_deg", "weight"},
    "obstacle": {"influence", "weight", "repel_gain", "rate_limit"},
    "settings": {"dt", "t_max", "damping", "rate_max"},
    "retime": {"smoothing_s", "hold_s"},
}


@dataclass(frozen=True, eq=False)
class PickScenario:
    """The pick mission plus the geometry the checks and figures need (SI, W frame).

    ``shelf`` the shelf box; ``zone`` the clearance zone the planner avoids;
    ``contact`` the Minkowski box whose signed distance is the quad–shelf gap;
    ``extent_below``/``extent_above`` (3,) the quad box around the CoM; ``margin``
    the required gap, m; ``object_min``/``object_max`` the object's box; ``grasp``
    the end-effector goal; ``quad`` the QuadParams; ``smoothing_s`` (T1, T2) and
    ``hold_s`` for :func:`deltaquad.plan.retime.retime`.
    """

    mission: Mission
    mission_free: Mission
    shelf: Box
    zone: Box
    contact: Box
    extent_below: np.ndarray
    extent_above: np.ndarray
    margin: float
    object_min: np.ndarray
    object_max: np.ndarray
    object_mass: float
    grasp: np.ndarray
    quad: dq.QuadParams
    smoothing_s: tuple[float, float]
    hold_s: float

    @property
    def arm(self) -> DeltaArm:
        """The Delta adapter of the mission."""
        return self.mission.arm  # type: ignore[return-value]

    def gap(self, s: np.ndarray) -> np.ndarray:
        """Quad box to shelf box gap at CoM positions s (N, 3), m (< 0: overlap)."""
        return self.contact.signed_distance(s)


def _box(lo, hi, name: str) -> Box:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return Box(center=0.5 * (lo + hi), half=0.5 * (hi - lo), name=name)


def _check(data: dict, source: str) -> None:
    check_sections(data, source, _KEYS, sorted(_KEYS))
    check_values(data, source, PICK)


def _masses(table: dict) -> dq.DeltaInertia:
    """DeltaInertia(**table): each value a finite number (MissionError naming
    ``[arm.masses].key`` otherwise), then DeltaInertia's own checks name a bad value."""
    import dataclasses

    known = [f.name for f in dataclasses.fields(dq.DeltaInertia)]
    extra = sorted(set(table) - set(known))
    if extra:
        raise ValueError(f"[arm.masses].{extra[0]} is not a field of DeltaInertia (known: {', '.join(known)})")
    for k, v in table.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise ValueError(f"[arm.masses].{k} = {v!r} is invalid: must be a finite number")
    return dq.DeltaInertia(**{k: float(v) for k, v in table.items()})


def pick_from_dict(data: dict, source: str = "<dict>") -> PickScenario:
    """Build the :class:`PickScenario` from parsed TOML; bad input raises
    :class:`~deltaquad.plan.validate.MissionError` (a ValueError) naming the file and key."""
    _check(data, source)
    return built(source, _pick, data)


def _pick(data: dict) -> PickScenario:
    quad = dq.QuadParams()
    geometry = dq.DeltaGeometry()
    arm = DeltaArm(geometry, quad.delta_mount_B, _masses(data["arm"]["masses"]))
    mi, ve, sh, ob = data["mission"], data["vehicle"], data["shelf"], data["object"]
    lo, hi = np.asarray(sh["min"], float), np.asarray(sh["max"], float)
    if lo.shape != (3,) or hi.shape != (3,) or not np.all(lo < hi):
        raise ValueError(f"shelf min = {lo}, max = {hi} m must be (3,) with min < max")
    margin = float(sh["margin"])
    if not margin > 0:
        raise ValueError(f"shelf margin = {margin} must be > 0 m")
    radius, up, down = (float(ve[k]) for k in ("rotor_disc_radius", "extent_above", "extent_below"))
    if not (radius > 0 and up > 0 and down > 0):
        raise ValueError(f"rotor_disc_radius = {radius}, extent_above = {up}, extent_below = {down} "
                         "must be > 0 m")
    e_xy = float(np.abs(quad.rotor_positions()[:, :2]).max()) + radius
    e_above, e_below = np.array([e_xy, e_xy, up]), np.array([e_xy, e_xy, down])
    contact = _box(lo - e_above, hi + e_below, "shelf_contact")
    zone = _box(lo - e_above - margin, hi + e_below + margin, "shelf_zone")
    size = np.asarray(ob["size"], float)
    cxy = np.asarray(ob["center_xy"], float)
    if size.shape != (3,) or not np.all(size > 0):
        raise ValueError(f"object size = {size} m must be three values > 0")
    if cxy.shape != (2,) or np.any(cxy - size[:2] / 2 < lo[:2]) or np.any(cxy + size[:2] / 2 > hi[:2]):
        raise ValueError(f"object center_xy = {cxy} m with size {size[:2]} must stand on the shelf top "
                         f"[{lo[:2]}, {hi[:2]}]")
    obj_min = np.array([*(cxy - size[:2] / 2), hi[2]])
    obj_max = np.array([*(cxy + size[:2] / 2), hi[2] + size[2]])
    grasp = np.array([cxy[0], cxy[1], obj_max[2]])
    try:
        theta_rest = dq.delta.inverse_kinematics(geometry, mi["rest_platform_D"])
    except ValueError as e:
        raise ValueError(f"[mission].rest_platform_D = {mi['rest_platform_D']} is invalid: {e}") from None
    body_goal = grasp - arm.position(theta_rest)
    if zone.signed_distance(body_goal)[0] <= 0:
        raise ValueError(f"grasp {grasp} m needs the CoM at {body_goal} m with the arm at rest, inside the "
                         f"clearance zone (distance {zone.signed_distance(body_goal)[0]:.3f} m <= 0)")
    if zone.signed_distance(mi["body_start"])[0] <= 0:
        raise ValueError(f"body_start = {mi['body_start']} m is inside the clearance zone")
    po, co, se, ap = data["position"], data["configuration"], data["settings"], data["obstacle"]
    mission = Mission(
        arm=arm, body_start=mi["body_start"], joints_start=theta_rest,
        position=PositionTask(goal=grasp, **po),
        actuation=MovingMassWeights(arm, quad.mass),
        configuration=ConfigurationTask(
            target=theta_rest, gain=co["gain"], rate_limit=np.deg2rad(co["rate_limit_deg"]),
            weight=co["weight"], tolerance=np.deg2rad(co["tolerance_deg"])),
        joint_limits=JointLimitPotential(buffer=np.deg2rad(data["joint_limits"]["buffer_deg"]),
                                         weight=data["joint_limits"]["weight"]),
        arm_limits=JointLimitPotential(buffer=np.deg2rad(data["passive_limits"]["buffer_deg"]),
                                       weight=data["passive_limits"]["weight"]),
        obstacles=(ObstacleAvoidance(zone, **{k: float(v) for k, v in ap.items()}),),
        settings=Settings(dt=se["dt"], t_max=se["t_max"], damping=se["damping"],
                          rate_max=np.asarray(se["rate_max"], float)),
        name=mi["name"], title=mi["title"],
    )
    tr = data["retime"]
    t1, t2 = (float(v) for v in tr["smoothing_s"])
    return PickScenario(
        mission=mission, mission_free=Mission(**{**mission.__dict__, "obstacles": ()}),
        shelf=_box(lo, hi, "shelf"), zone=zone, contact=contact, extent_below=e_below,
        extent_above=e_above, margin=margin, object_min=obj_min, object_max=obj_max,
        object_mass=float(ob["mass"]), grasp=grasp, quad=quad, smoothing_s=(t1, t2),
        hold_s=float(tr["hold_s"]),
    )


def load_pick(path: str | Path = SCENARIO) -> PickScenario:
    """Read a pick mission (a path, or a shipped scenario's name; default
    ``scenarios/pick_shelf.toml``; its ``base`` chain merged) into a :class:`PickScenario`."""
    from ..scenarios import read

    path = find(path)
    return pick_from_dict(read(path), str(path))


def flight_reference(sc: PickScenario, result: PlanResult | None = None) -> FlightReference:
    """The pick's flight reference: its plan (``result``, planned here when None) retimed at
    100 Hz with the file's smoothing and hold (:func:`deltaquad.plan.retime.retime`)."""
    r = plan(sc.mission) if result is None else result
    st = sc.mission.settings
    return retime(r.q, st.dt, sc.arm, st.rate_max, sc.smoothing_s, sc.hold_s)
