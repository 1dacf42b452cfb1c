"""The shelf pick flown in the MuJoCo simulator.

``fly_pick_shelf(out_dir, quick=False)`` loads ``scenarios/pick_shelf_flight.toml``
(:func:`load_pick_flight`): a flight whose trajectory segments are the planned
reference of the mission ``pick_shelf.toml`` (quad CoM s(t), yaw, platform p_D(t), with
their velocities and the acceleration s̈(t), the position loop's feedforward; see
docs/scenarios.md), builds the scene with the mission's shelf as a static collision
box and the planner's quad box (rotor discs included) as a collision box on the
airframe, and flies it with the flight controller's end-effector world hold
(eq. 3.11 with the full attitude: the target x_d,W = s + R_z(ψ)(mount_B + p_D) is
held against the measured pose, so the platform stays on the plan while the body
tilts). During the flight an observer reads MuJoCo every physics tick:

* the platform site's world position (the end-effector, truth),
* the contacts between any vehicle geom and the shelf (``data.contact``),
* every 10 ms the quad-box and airframe-box distances to the shelf
  (``mj_geomDistance``, exact for the tilted boxes),

and the arm's clearance is computed from the truth joints and attitude on the
kinematic links (the Delta's links have no collision geoms in the MJCF).

Metrics (SI): ``ee_goal_error_max_m`` / ``_rms_m`` / ``_final_m`` over the hold
phase (the reference at rest at the goal, from ``settle_s`` after the reference
ends to the end of the flight), ``ee_track_error_max_m`` (platform vs planned
platform over the whole flight), ``min_clearance_m`` (quad box to shelf),
``min_airframe_clearance_m``, ``min_arm_clearance_m``, ``contacts`` (observer ticks
with a vehicle-shelf contact), ``termination``. Writes ``pick_shelf_flight.png``
(planned vs flown quad and end-effector paths, end-effector error vs time) and
``metrics_pick_shelf_flight.json``.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from deltaquad.plan.pick_scenario import PickScenario
from deltaquad.plan.retime import FlightReference
from deltaquad.sim.plant import ENVELOPE_GEOM, SHELF_GEOM
from deltaquad.sim.scenario import Scenario, ScenarioError

SCENARIO = "pick_shelf_flight"  # the shipped flight (deltaquad.scenarios.find)
HOLD_DELAY_S = 1.0  # s after the reference comes to rest at the goal before the hold is judged


@dataclass(frozen=True, eq=False)
class PickFlight:
    """A flyable pick: the simulator scenario, the reference, the mission, and the timing
    (``lead_in_s``: the settle hover before the reference starts, ``hold_s`` after it ends, s)."""

    scenario: Scenario
    reference: FlightReference
    pick: PickScenario
    lead_in_s: float
    hold_s: float

    @property
    def t_reference_end(self) -> float:
        """Simulator time at which the reference ends (its last sample), s."""
        return self.lead_in_s + float(self.reference.t[-1])


def load_pick_flight(path: str | Path = SCENARIO, overrides: list[str] | None = None,
                     hold_s: float | None = None) -> PickFlight:
    """Read a pick flight (a flight file whose trajectory is one mission's planned
    reference; ``hold_s``: the hover after the reference ends, replacing the file's)."""
    from deltaquad.sim.scenario import load_scenario

    s = load_scenario(path, overrides)
    if len(s.trajectory.planned) != 1:
        raise ScenarioError(f"{path}: a pick flight flies one planned mission; its trajectory plans "
                            f"{len(s.trajectory.planned)}")
    ref, pick = next(iter(s.trajectory.planned.values()))
    t_ref = float(ref.t[-1] - ref.t[0])
    if hold_s is not None:
        s = dataclasses.replace(s, duration=t_ref + hold_s)
    hold = s.duration - t_ref
    if not hold > HOLD_DELAY_S:
        raise ScenarioError(f"{path}: the hold after the reference ({hold:g} s) must be > {HOLD_DELAY_S} s")
    return PickFlight(s, ref, pick, s.settle, hold)


def build_scene(f: PickFlight):
    """MuJoCo model: the simulator's vehicle with the quad box on the airframe and the
    mission's shelf in the scene (what ``build_model`` puts in for a planned mission)."""
    from deltaquad.sim.plant import build_model

    return build_model(f.scenario)


class FlightObserver:
    """Reads the truth every physics tick during the run (see the module doc)."""

    every_s = 1e-3

    def __init__(self, model, distance_every: int = 10, distmax: float = 1.0):
        import mujoco

        self.mj = mujoco
        self.shelf = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, SHELF_GEOM)
        self.env = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, ENVELOPE_GEOM)
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "platform")
        af = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "airframe")
        self.frame = [g for g in range(model.ngeom) if model.geom_bodyid[g] == af and g != self.env
                      and model.geom_contype[g]]
        root = model.body_rootid
        self.vehicle_geom = np.array([root[model.geom_bodyid[g]] == af for g in range(model.ngeom)])
        self.every, self.distmax, self.k = distance_every, distmax, 0
        self.t, self.ee, self.pos, self.quat = [], [], [], []
        self.td, self.d_env, self.d_frame = [], [], []
        self.contact_ticks, self.max_penetration = 0, 0.0
        self._fromto = np.zeros(6)

    def __call__(self, plant) -> None:
        m, d = plant.model, plant.data
        self.t.append(float(d.time))
        self.ee.append(d.site_xpos[self.site].copy())
        self.pos.append(d.qpos[0:3].copy())
        self.quat.append(d.qpos[3:7].copy())
        hit = False
        for c in d.contact[:d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if (g1 == self.shelf and self.vehicle_geom[g2]) or (g2 == self.shelf and self.vehicle_geom[g1]):
                hit = True
                self.max_penetration = max(self.max_penetration, -float(c.dist))
        self.contact_ticks += hit
        if self.k % self.every == 0:
            gd = self.mj.mj_geomDistance
            self.td.append(float(d.time))
            self.d_env.append(gd(m, d, self.env, self.shelf, self.distmax, self._fromto))
            self.d_frame.append(min(gd(m, d, g, self.shelf, self.distmax, self._fromto) for g in self.frame))
        self.k += 1

    def arrays(self) -> dict:
        return {k: np.asarray(getattr(self, k)) for k in ("t", "ee", "pos", "quat", "td", "d_env", "d_frame")}


def _rot(q: np.ndarray) -> np.ndarray:
    w, x, y, z = (q / np.linalg.norm(q, axis=1, keepdims=True)).T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def arm_clearance_tilted(sc: PickScenario, s_W: np.ndarray, q_WB: np.ndarray, theta: np.ndarray,
                         per_link: int = 8) -> np.ndarray:
    """Smallest distance from the arm links (kinematic, at the truth joints and attitude)
    to the shelf, (N,) m: points of ``DeltaArm.links`` rotated by R_WB and moved to s_W."""
    pts = np.einsum("nij,nabj->nabi", _rot(q_WB), sc.arm.links(theta)) + s_W[:, None, None, :]
    f = np.linspace(0.0, 1.0, per_link + 1)[:, None]
    segs = [pts[:, :, 0, None] + f * (pts[:, :, 1, None] - pts[:, :, 0, None]),
            pts[:, :, 1, None] + f * (pts[:, :, 2, None] - pts[:, :, 1, None])]
    allp = np.concatenate(segs, axis=2).reshape(len(s_W), -1, 3)
    return sc.shelf.signed_distance(allp.reshape(-1, 3)).reshape(len(s_W), -1).min(axis=1)


def fly_pick(f: PickFlight, out_dir: str | Path | None = None) -> tuple[dict, dict]:
    """Fly ``f``; return (metrics, traces). ``out_dir``: write the run's log there."""
    from deltaquad.sim.logio import read_stream_numpy
    from deltaquad.sim.runner import run_scenario
    from deltaquad.sim.world import object_box

    model = build_scene(f)
    obs = FlightObserver(model)
    run_dir = Path(out_dir) / "run" if out_dir is not None else None
    obj = object_box("object", 0.5 * (f.pick.object_min + f.pick.object_max), f.pick.object_max - f.pick.object_min)
    m = run_scenario(f.scenario, run_dir, observer=obs, model=model, objects=[obj])
    a = obs.arrays()
    ref = f.reference
    t_ref = ref.t + f.lead_in_s
    x_plan = np.column_stack([np.interp(a["t"], t_ref, ref.x_W[:, i]) for i in range(3)])
    s_plan = np.column_stack([np.interp(a["t"], t_ref, ref.s_W[:, i]) for i in range(3)])
    e_track = np.linalg.norm(a["ee"] - x_plan, axis=1)
    e_goal = np.linalg.norm(a["ee"] - f.pick.grasp, axis=1)
    hold = a["t"] >= f.t_reference_end + HOLD_DELAY_S
    theta = None
    if run_dir is not None:
        tr = read_stream_numpy(run_dir, "truth")
        theta_cols = [c for c in tr if c.startswith("arm")] or [c for c in tr if c.startswith("theta")]
        if len(theta_cols) == 3:
            idx = np.searchsorted(tr["t"], a["t"] - 0.5e-3).clip(0, len(tr["t"]) - 1)
            theta = np.column_stack([tr[c][idx] for c in theta_cols])
    if theta is None:  # no log: the planned joints
        theta = np.column_stack([np.interp(a["t"], t_ref, ref.theta[:, i]) for i in range(3)])
    arm_gap = arm_clearance_tilted(f.pick, a["pos"], a["quat"], theta)
    metrics = {
        "termination": m["termination"],
        "sensors": "perfect" if f.scenario.sensors.perfect else "all models on",
        "duration_s": f.scenario.sim_duration,
        "reference_end_s": f.t_reference_end,
        "hold_judged_from_s": f.t_reference_end + HOLD_DELAY_S,
        "grasp_W": f.pick.grasp.tolist(),
        "ee_goal_error_max_m": float(e_goal[hold].max()) if hold.any() else float("nan"),
        "ee_goal_error_rms_m": float(np.sqrt(np.mean(e_goal[hold] ** 2))) if hold.any() else float("nan"),
        "ee_goal_error_final_m": float(e_goal[-1]),
        "ee_track_error_max_m": float(e_track.max()),
        "ee_track_error_rms_m": float(np.sqrt(np.mean(e_track ** 2))),
        "quad_track_error_max_m": float(np.linalg.norm(a["pos"] - s_plan, axis=1).max()),
        "min_clearance_m": float(np.min(a["d_env"])),
        "planned_min_clearance_m": float(f.pick.gap(ref.s_W).min()),
        "clearance_required_m": f.pick.margin,
        "min_airframe_clearance_m": float(np.min(a["d_frame"])),
        "min_arm_clearance_m": float(arm_gap.min()),
        "contacts": int(obs.contact_ticks),
        "max_penetration_m": obs.max_penetration,
        "max_position_error_m": m["max_position_error_m"],
        "rms_attitude_error_deg": m["rms_attitude_error_deg"],
        "wall_time_s": m["wall_time_s"],
    }
    traces = dict(a, x_plan=x_plan, s_plan=s_plan, e_track=e_track, e_goal=e_goal, arm_gap=arm_gap)
    return metrics, traces


def plot_flight(f: PickFlight, metrics: dict, tr: dict):
    """Planned vs flown quad and end-effector paths (side and top views) and the
    end-effector errors vs time."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    sh = f.pick.shelf
    lo, hi = sh.center - sh.half, sh.center + sh.half
    ref = f.reference
    for k, (i, j, name) in enumerate(((0, 2, "side view (x-z)"), (0, 1, "top view (x-y)"))):
        a = ax[k]
        a.add_patch(Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], color="0.75", label="shelf"))
        a.plot(ref.s_W[:, i], ref.s_W[:, j], "C0--", lw=1.2, label="quad CoM, planned")
        a.plot(tr["pos"][:, i], tr["pos"][:, j], "C0-", lw=0.9, label="quad CoM, flown")
        a.plot(ref.x_W[:, i], ref.x_W[:, j], "C3--", lw=1.2, label="end-effector, planned")
        a.plot(tr["ee"][:, i], tr["ee"][:, j], "C3-", lw=0.9, label="end-effector, flown")
        a.plot(f.pick.grasp[i], f.pick.grasp[j], "k*", ms=10, label="goal")
        a.set_xlabel(f"{'xyz'[i]} [m]")
        a.set_ylabel(f"{'xyz'[j]} [m]")
        a.set_title(name)
        a.set_aspect("equal")
        a.set_xlim(min(ref.s_W[:, i].min(), lo[i]) - 0.25, hi[i] + 0.05)
    ax[0].legend(fontsize=7, loc="upper left")
    a = ax[2]
    a.semilogy(tr["t"], np.maximum(tr["e_track"], 1e-5) * 1e3, "C3", lw=0.9, label="vs planned platform")
    a.semilogy(tr["t"], np.maximum(tr["e_goal"], 1e-5) * 1e3, "C2", lw=0.9, label="vs goal")
    a.axhline(5.0, color="k", ls=":", lw=1, label="5 mm")
    a.axvspan(metrics["hold_judged_from_s"], tr["t"][-1], color="C2", alpha=0.12, label="hold (judged)")
    a.set_xlabel("t [s]")
    a.set_ylabel("end-effector error [mm]")
    a.set_title(f"goal error in the hold: max {metrics['ee_goal_error_max_m'] * 1e3:.2f} mm; "
                f"min clearance {metrics['min_clearance_m'] * 1e3:.0f} mm, contacts {metrics['contacts']}",
                fontsize=9)
    a.legend(fontsize=7)
    fig.tight_layout()
    return fig


def fly_pick_shelf(out_dir: str | Path, quick: bool = False) -> dict:
    """Plan the shelf pick, fly it in the simulator, write the figure (PNG, and SVG unless
    ``quick``), ``metrics_pick_shelf_flight.json`` and the run's log under out_dir; return
    the metrics (module doc). ``quick``: perfect sensors and a shorter hold (2 s), for tests."""
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    over = ["sensors.perfect=true"] if quick else []
    f = load_pick_flight(SCENARIO, over, hold_s=2.0 if quick else None)
    metrics, tr = fly_pick(f, out)
    metrics["quick"] = quick
    fig = plot_flight(f, metrics, tr)
    fig.savefig(out / "pick_shelf_flight.png", dpi=70 if quick else 150)
    if not quick:
        fig.savefig(out / "pick_shelf_flight.svg")
    plt.close(fig)
    with (out / "metrics_pick_shelf_flight.json").open("w") as fh:
        json.dump(metrics, fh, indent=2, sort_keys=True)
    return metrics


__all__ = ["fly_pick_shelf", "load_pick_flight", "fly_pick", "build_scene", "PickFlight", "FlightObserver",
           "arm_clearance_tilted", "plot_flight"]
