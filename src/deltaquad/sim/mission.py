"""Fly a planned pick-and-place mission (:mod:`deltaquad.plan.pick_place`) and judge it.

The flight is an ordinary flight scenario: the stitched reference as a planned segment of
both tracks, the object a free box resting on shelf A (``payload.attached = false``), the
gripper's grasp and release as payload events (with a gripper in the model they switch its
adhesion on and off, :class:`deltaquad.sim.mjcf.Gripper`), the shelves and the obstacle as
static boxes, the landing legs under the airframe. The controller knows neither the
object's mass nor that it holds it: the L1, the position loop's integrators and the payload
estimate take it up.

A :class:`MissionWatch` observer samples the scene every 10 ms of simulated time: the
vehicle, the end-effector site, the object (pose and speed), every touching contact
(distance <= 0) and the rotor box's distance to each static box (``mj_geomDistance``).
:func:`judge` turns that into the outcome. The mission ``completed`` only when the flight
was flown to its end and the object rests on shelf B within ``place.tolerance`` of its
target, having been grasped, carried and released, with no unplanned contact; otherwise it
is ``mission_failed`` with the leg and the reason (``grasp missed``, ``object dropped``
(off the pad between the lift and the lowering), ``collision``, ``not placed``, ``timeout``, or the flight's own termination: ``crashed``,
...). Planned contacts: the object on shelf A, the pad on the object from
the descent to the retreat, the object on shelf B from the lowering on, the legs on the floor
during take-off and landing. Every other touching pair is an unplanned contact (counted once
per onset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from ..plan.pick_place import LEGS, MissionPlan
from .mission_flight import FLIGHT_BASE, check_flight, flight_tables
from ..rotation import rotation_from_quat
from .mjcf import Gripper

WATCH_S = 0.01            # s between the observer's samples
#: The serial arm flies the plan with its tool this far forward of where the Delta's platform
#: is (in D, m), and the vehicle that far behind, so the end effector's path in W is the
#: plan's: on its yaw axis (the Delta's rest point) a small correction of the tool point
#: would swing the serial arm's base yaw by up to 180 degrees.
SERIAL_TOOL_OFFSET_D = (0.06, 0.0, 0.0)
HELD_TOLERANCE = 0.015    # m: the centre of the object's top face this close to the pad's = held
REST_SPEED = 0.01         # m/s: the object at rest on the shelf
REST_TILT_DEG = 5.0       # deg: the object upright
LIFTED_OFF = 0.003        # m: the object this far above where it stood = lifted off the shelf


def _category(model: mujoco.MjModel, g: int) -> str:
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
    if name.startswith("gear_"):
        return "gear"
    if name:
        return {"payload": "object", "gripper_pad": "pad", "rotor_envelope": "rotors"}.get(name, name)
    body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g])) or f"body{g}"
    return body


@dataclass
class MissionWatch:
    """The observer of :func:`deltaquad.sim.runner.run_scenario` (reads the scene only)."""

    settle: float
    box_names: tuple[str, ...]
    every_s: float = WATCH_S
    t: list = field(default_factory=list)
    vehicle: list = field(default_factory=list)
    ee: list = field(default_factory=list)
    obj: list = field(default_factory=list)
    obj_quat: list = field(default_factory=list)
    obj_speed: list = field(default_factory=list)
    clearance: list = field(default_factory=list)
    contacts: list = field(default_factory=list)   # per sample: set of (category, category)
    _ids: dict | None = None

    def _setup(self, model: mujoco.MjModel) -> None:
        n2i = lambda kind, name: mujoco.mj_name2id(model, kind, name)  # noqa: E731
        jp = n2i(mujoco.mjtObj.mjOBJ_JOINT, "payload")
        self._ids = {
            "af": n2i(mujoco.mjtObj.mjOBJ_BODY, "airframe"), "ee": n2i(mujoco.mjtObj.mjOBJ_SITE, "end_effector"),
            "obj": n2i(mujoco.mjtObj.mjOBJ_BODY, "payload"), "obj_dof": int(model.jnt_dofadr[jp]),
            "rotors": n2i(mujoco.mjtObj.mjOBJ_GEOM, "rotor_envelope"),
            "boxes": [n2i(mujoco.mjtObj.mjOBJ_GEOM, b) for b in self.box_names],
            "cat": [_category(model, g) for g in range(model.ngeom)],
        }

    def __call__(self, plant) -> None:
        m, d = plant.model, plant.data
        if self._ids is None:
            self._setup(m)
        ids = self._ids
        self.t.append(float(d.time) - self.settle)
        self.vehicle.append(d.xpos[ids["af"]].copy())
        self.ee.append(d.site_xpos[ids["ee"]].copy())
        self.obj.append(d.xpos[ids["obj"]].copy())
        self.obj_quat.append(d.xquat[ids["obj"]].copy())
        self.obj_speed.append(float(np.linalg.norm(d.qvel[ids["obj_dof"]:ids["obj_dof"] + 3])))
        fromto = np.zeros(6)
        self.clearance.append(min((mujoco.mj_geomDistance(m, d, ids["rotors"], b, 1.0, fromto)
                                   for b in ids["boxes"]), default=math.inf) if ids["rotors"] >= 0 else math.inf)
        cat = ids["cat"]
        pairs = set()
        for i in range(d.ncon):
            c = d.contact[i]
            if c.dist <= 0.0:
                pairs.add(tuple(sorted((cat[c.geom1], cat[c.geom2]))))
        self.contacts.append(pairs)

    def arrays(self) -> dict:
        return {"t": np.array(self.t), "vehicle": np.array(self.vehicle).reshape(-1, 3),
                "ee": np.array(self.ee).reshape(-1, 3), "obj": np.array(self.obj).reshape(-1, 3),
                "obj_quat": np.array(self.obj_quat).reshape(-1, 4), "obj_speed": np.array(self.obj_speed),
                "clearance": np.array(self.clearance)}


def planned_contact(pair: tuple[str, str], t: float, mp: MissionPlan) -> bool:
    """Whether the touching ``pair`` (sorted categories) is part of the mission at reference time t."""
    leg = mp.leg
    rules = {
        ("object", "shelf_a"): True,  # where it stands (a box dropped back is the judge's "dropped")
        ("object", "pad"): leg("descend").t0 <= t < leg("retreat").t1,
        ("object", "shelf_b"): t >= leg("lower").t0,
        ("floor", "gear"): t < leg("takeoff").t1 or t >= leg("land").t0,
    }
    return rules.get(pair, False)


def _tilt_deg(q: np.ndarray) -> float:
    """Angle between the object's z axis and the world's [deg], of its quaternion q_WB (w, x, y, z)."""
    return math.degrees(math.acos(float(np.clip(rotation_from_quat(q)[2, 2], -1.0, 1.0))))


def judge(mp: MissionPlan, w: dict, contacts: list, flight: dict, pad_below: float = 0.0) -> dict:
    """The mission's termination and metrics from the observer's samples ``w``/``contacts``
    and the flight's metrics ``flight`` (module doc). ``pad_below`` [m]: the pad's face below
    the end-effector site (0 for the Delta's disc, the ball's radius on the serial arm)."""
    mi, ref = mp.mission, mp.reference
    t = w["t"]
    in_ref = t >= 0
    x_ref = np.column_stack([np.interp(t, ref.t, ref.x_W[:, i]) for i in range(3)])
    s_ref = np.column_stack([np.interp(t, ref.t, ref.s_W[:, i]) for i in range(3)])
    # held: the centre of the object's top face (its own axes: a swinging object turns about it)
    # at the pad's face
    up = rotation_from_quat(w["obj_quat"].reshape(-1, 4))[:, :, 2]  # the object's z axis in W
    top = w["obj"] + (mi.object_size[2] / 2) * up
    held = np.linalg.norm(top - (w["ee"] - [0.0, 0.0, pad_below]), axis=1) < HELD_TOLERANCE
    end_t = float(t[-1]) if len(t) else -math.inf
    failures: list[tuple[float, str, str]] = []  # (t, leg, reason)

    def window(a: float, b: float) -> np.ndarray:
        return (t >= a - 1e-9) & (t <= b + 1e-9)

    # contacts: onsets of unplanned touching pairs
    unplanned, prev = [], set()
    for k, pairs in enumerate(contacts):
        bad = {p for p in pairs if not planned_contact(p, t[k], mp)}
        for p in sorted(bad - prev):
            unplanned.append((float(t[k]), p))
        prev = bad
    for tk, p in unplanned[:1]:
        failures.append((tk, mp.leg_at(tk), f"collision: {p[0]} touched {p[1]}"))

    lift, grasp, place = mp.leg("lift"), mp.leg("grasp"), mp.leg("place")
    grasped = False
    if end_t >= lift.t1:
        k = int(np.searchsorted(t, lift.t1))
        risen = float(w["obj"][k, 2] - mi.object_actual[2])
        lifted = float(x_ref[k, 2] - pad_below - mi.grasp_point[2])  # the planned end effector's rise so far
        grasped = bool(held[k] and lifted > 0 and risen > 0.5 * lifted)
        lw = window(lift.t0, lift.t1)
        peak = float(np.max(w["obj"][lw, 2]) - mi.object_actual[2]) if lw.any() else 0.0
        if not grasped and lw.any() and held[np.argmax(lw)] and peak > LIFTED_OFF and (lw & ~held).any():
            # held at the lift's start and lifted off the shelf, then lost: pulled off the pad
            kd = int(np.argmax(lw & ~held))
            failures.append((float(t[kd]), "lift", f"object dropped: pulled off the pad in the lift (it rose "
                             f"{1000 * peak:.0f} mm with the pad, then fell back); the lift was faster than the "
                             "pad's attraction can hold the object"))
        elif not grasped:
            gap = float(np.linalg.norm(top[k] - (w["ee"][k] - [0, 0, pad_below])))
            failures.append((float(t[k]), "lift", f"grasp missed: the object rose {1000 * risen:.0f} mm while the "
                             f"end effector's reference rose {1000 * lifted:.0f} mm, and is {1000 * gap:.0f} mm from "
                             "the pad"))
    dropped_t = None
    if grasped:
        carry = window(lift.t1, mp.leg("lower").t0)  # from the lowering on, shelf B may take it off the pad
        lost = carry & ~held
        if lost.any():
            dropped_t = float(t[np.argmax(lost)])
            failures.append((dropped_t, mp.leg_at(dropped_t), "object dropped: the centre of its top face moved "
                             f"more than {1000 * HELD_TOLERANCE:.0f} mm off the pad before the release (slipped or "
                             "fell)"))
    placed, place_err = False, math.nan
    if len(t):
        last = w["obj"][-1]
        place_err = float(np.linalg.norm(last - mi.place_target))
        placed = bool(grasped and dropped_t is None and end_t >= mp.release and place_err <= mi.place_tolerance
                      and w["obj_speed"][-1] < REST_SPEED and _tilt_deg(w["obj_quat"][-1]) < REST_TILT_DEG
                      and not held[-1])
        if grasped and dropped_t is None and end_t >= mp.release and not placed:
            failures.append((end_t, "place", f"not placed: the object ends {1000 * place_err:.1f} mm from its target "
                             f"(tolerance {1000 * mi.place_tolerance:.0f} mm), speed {w['obj_speed'][-1]:.3f} m/s, "
                             f"tilt {_tilt_deg(w['obj_quat'][-1]):.1f} deg"))
    ee_err = np.linalg.norm(w["ee"] - x_ref, axis=1)
    veh_err = np.linalg.norm(w["vehicle"] - s_ref, axis=1)
    gw, pw = window(*grasp.still), window(*place.still)
    takeoff = window(0.0, mp.leg("takeoff").t1)
    sag = float(np.max(s_ref[takeoff, 2] - w["vehicle"][takeoff, 2])) if takeoff.any() else math.nan
    legs_err = {}
    for leg in mp.legs:
        sel = window(leg.t0, leg.t1) & in_ref
        legs_err[leg.name] = float(veh_err[sel].max() * 1000) if sel.any() else None
    ref_end = float(ref.t[-1])
    flown = flight["termination"] == "completed" and end_t >= ref_end - 2 * WATCH_S
    if flight["termination"] != "completed":
        failures.append((end_t, mp.leg_at(end_t), f"the flight ended {flight['termination']} at t = {end_t:.2f} s"))
    elif not flown:
        failures.append((end_t, mp.leg_at(end_t), f"timeout: the flight stopped at t = {end_t:.2f} s, before the "
                         f"mission's end at {ref_end:.2f} s"))
    health = [h for h in flight.get("health", []) if h in ("battery_low", "landing", "arm_frozen", "imu_lost")]
    if health:
        failures.append((end_t, mp.leg_at(end_t), f"the flight code's health monitor acted: {', '.join(health)}"))
    failures.sort(key=lambda f: f[0])
    ok = flown and grasped and placed and not unplanned and not health
    m = {
        "termination": "completed" if ok else "mission_failed",
        "grasped": grasped, "placed": placed,
        "place_error_mm": 1000 * place_err,
        "ee_world_error_grasp_mm": float(ee_err[gw].max() * 1000) if gw.any() else None,
        "ee_world_error_place_mm": float(ee_err[pw].max() * 1000) if pw.any() else None,
        "max_vehicle_tracking_error_mm": float(veh_err[in_ref].max() * 1000) if in_ref.any() else None,
        "takeoff_sag_mm": 1000 * sag,
        "min_rotor_clearance_mm": float(np.min(w["clearance"][in_ref]) * 1000) if in_ref.any() else None,
        "unplanned_contacts": len(unplanned),
        "mission_time_s": ref_end,
        "energy_used_J": flight.get("energy_used_J"),
        "vehicle_tracking_error_by_leg_mm": legs_err,
    }
    if not ok:
        tf, leg, reason = failures[0] if failures else (end_t, mp.leg_at(end_t), "unknown")
        m.update({"failed_leg": leg, "failure_reason": reason, "failed_at_s": tf})
    if unplanned:
        m["unplanned_contact_list"] = [{"t": tk, "leg": mp.leg_at(tk), "pair": list(p)} for tk, p in unplanned[:20]]
    return m


def flight_dict(mp: MissionPlan, key: str) -> dict:
    """The flight scenario (tables of deltaquad.sim.scenario) that flies the mission: the
    file's ``[flight]`` tables (its ``arm``, the Delta by default) with the reference, the
    object and the gripper's events."""
    mi = mp.mission
    # both tracks from the plan: the Delta's platform point, or the serial arm's tool point in D
    fl = flight_tables(mi.flight, {"segments": [{"plan": key}]}, {"segments": [{"plan": key}]}, {
        "mass": mi.object_mass, "attached": False, "position": [float(v) for v in mi.object_actual],
        "events": [{"t": mp.grasp_on, "action": "grasp"}, {"t": mp.release, "action": "release"}]})
    fl["duration"] = float(mp.reference.t[-1])
    return fl


def flown_plan(mp: MissionPlan, arm: str) -> tuple[MissionPlan, float]:
    """The plan as the arm flies it, and the pad's depth below the end-effector site: the
    Delta flies ``mp`` itself (0); the serial arm its tool SERIAL_TOOL_OFFSET_D forward of the
    Delta's platform and the vehicle as far behind, the tool point the ball pad's radius higher
    (D is parallel to W at the plan's yaw 0), which is also the depth returned."""
    if arm != "serial":
        return mp, 0.0
    import dataclasses

    pad_below = float(mp.mission.gripper["radius"])
    off = np.asarray(SERIAL_TOOL_OFFSET_D, float)
    up = np.array([0.0, 0.0, pad_below])
    ref = dataclasses.replace(mp.reference, s_W=mp.reference.s_W - off, p_D=mp.reference.p_D + off + up,
                              x_W=mp.reference.x_W + up)
    return dataclasses.replace(mp, reference=ref), pad_below


def fly_mission(mp: MissionPlan, key: str, base_dir: Path, out: Path, *, overrides=(), max_time=None,
                progress=False, overwrite=False) -> tuple[dict, dict]:
    """Fly ``mp`` into ``out``; (the flight's metrics, the mission's judgement with the arm
    flown, ``arm``). The arm is the flight's ``arm``: the mission file's ``flight.arm`` (the
    Delta by default), or ``arm=...`` in ``overrides`` (the flight's ``--set``)."""
    from .plant import build_model
    from .quicklook import plot_run
    from .runner import run_scenario
    from .scenario import apply_overrides, scenario_from_dict

    mi = mp.mission
    fl = apply_overrides(flight_dict(mp, key), list(overrides))
    mp, pad_below = flown_plan(mp, fl.get("arm", "delta"))
    s = scenario_from_dict(fl, base_dir=base_dir, name=f"{mi.name}-flight", plans={key: (mp.reference, mi)})
    gripper = Gripper(**{k: float(v) for k, v in mi.gripper.items()})
    model = build_model(s, boxes=mi.boxes, envelope_B=(-mi.extent_below, mi.extent_above),
                        payload_size=tuple(mi.object_size), gripper=gripper, gear_height=mi.gear_height)
    watch = MissionWatch(settle=s.settle, box_names=tuple(b[0] for b in mi.boxes))
    fm = run_scenario(s, out, model=model, observer=watch, progress=progress, max_time=max_time,
                      overwrite=overwrite)
    fm["figure"] = plot_run(out).name
    w = watch.arrays()
    jm = {"arm": s.arm, **judge(mp, w, watch.contacts, fm, pad_below)}
    est = _payload_estimate(out, mp, s.settle)
    jm["payload_mass_estimate_g"] = est
    np.savez_compressed(out / "mission_watch.npz", **w)
    return fm, jm


def _payload_estimate(out: Path, mp: MissionPlan, settle: float) -> float | None:
    """The controller's payload-mass estimate [g], its median over the carry leg (NaN-free
    samples; None when the controller does not estimate)."""
    from .logio import read_stream_numpy

    try:
        tel = read_stream_numpy(out, "telemetry")
    except (FileNotFoundError, OSError, KeyError):
        return None
    t = tel["t"] - settle
    c = mp.leg("carry")
    sel = (t >= c.t0) & (t <= c.t1) & np.isfinite(tel["payload_mass"])
    return float(np.median(tel["payload_mass"][sel]) * 1000) if sel.any() else None


__all__ = ["MissionWatch", "judge", "flight_dict", "flight_tables", "check_flight", "FLIGHT_BASE", "flown_plan",
           "fly_mission",
           "planned_contact", "LEGS"]
