"""Body poses and shapes of a run, from its log (what ``deltaquad run`` writes).

The log has the airframe's pose (stream ``truth``: position, quaternion q_WB, the arm's
joint angles), the rotor speeds (``motors``), the end effector's world position and
the payload body's pose (``arm``). The arm's links are not logged: their poses come
from the logged joint angles through the library's kinematics (Delta:
:func:`deltaquad.delta.forward_kinematics` and :func:`deltaquad.delta.elbows`; serial
arm: its joint chain, whose tool point :func:`deltaquad.serial.forward_kinematics`
checks in the tests). The replay page, the MCAP export and the animation all read
poses from here, so they show the same thing.

Frames form a tree (``Track.parent``): ``world`` -> ``airframe`` (the logged pose) ->
``rotor_k`` (spin angle about z_B, integrated from the logged speed) and ``arm_base``
(frame D at ``QuadParams.delta_mount_B``, axes parallel to B) -> the arm's links;
``payload`` and ``end_effector`` hang from ``world``. Quaternions are (w, x, y, z),
positions in metres, times in seconds of simulated time.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..sim.logio import read_stream_numpy

#: Display width of a Delta parallelogram (distance between its two rods) [m], assumed:
#: the geometry has no such parameter (the model treats each parallelogram as one link).
PARALLELOGRAM_WIDTH = 0.03
#: Propeller radius drawn [m]: 7-inch propellers (thesis 2.1).
PROP_RADIUS = 0.0889
#: Azimuth of Delta arm i about +z of D from +x [rad] (docs/conventions.md).
PHI = np.radians([-90.0, 30.0, 150.0])


class RunError(ValueError):
    """A run directory cannot be read (missing log, unknown arm, ...); names the path."""


@dataclass(frozen=True)
class Track:
    """One frame over time: pose relative to ``parent`` at times ``t``; p (N,3) m, q (N,4) wxyz."""

    name: str
    parent: str
    t: np.ndarray
    p: np.ndarray
    q: np.ndarray


@dataclass(frozen=True)
class Shape:
    """A primitive fixed in a frame: ``kind`` 'box' | 'cylinder' (axis z) | 'sphere';
    ``size`` full extents (x, y, z) [m] (cylinder: diameter, diameter, height);
    ``pos``/``quat`` its pose in the frame; ``rgba`` 0..1; ``role`` a hint for the
    viewers ('disc': a rotor disc drawn with the rotor's speed)."""

    kind: str
    size: tuple
    pos: tuple = (0.0, 0.0, 0.0)
    quat: tuple = (1.0, 0.0, 0.0, 0.0)
    rgba: tuple = (0.6, 0.6, 0.65, 1.0)
    role: str = ""

    def to_dict(self) -> dict:
        d = {"kind": self.kind, "size": list(self.size), "pos": list(self.pos), "quat": list(self.quat),
             "rgba": list(self.rgba)}
        if self.role:
            d["role"] = self.role
        return d


@dataclass
class RunView:
    """A run read for display: the scenario, the streams used, frame tracks and shapes."""

    run_dir: Path
    scenario: dict
    arm: str
    tracks: list[Track]
    shapes: dict[str, list[Shape]]
    world: list[dict]
    streams: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    rotor_omega: np.ndarray | None = None  # (N, 4) rad/s at the truth times
    omega_max: float = 1400.0
    spec: object = None  # the run's Scenario (deltaquad.sim.scenario), parsed from ``scenario``

    def track(self, name: str) -> Track:
        for tr in self.tracks:
            if tr.name == name:
                return tr
        raise KeyError(f"no frame {name!r} (frames: {', '.join(t.name for t in self.tracks)})")

    def world_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World pose of frame ``name`` at the truth times, composed along the tree: p (N,3), q (N,4)."""
        tr = self.track(name)
        if tr.parent == "world":
            return tr.p, tr.q
        pp, pq = self.world_pose(tr.parent)
        return pp + quat_rotate(pq, tr.p), quat_mul(pq, tr.q)


# ---- quaternion helpers (wxyz, vectorised; the display's own bookkeeping) ----

def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a b, (..., 4) wxyz."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R(q) v for unit quaternions q (..., 4) wxyz and vectors v (..., 3)."""
    q = np.asarray(q, float)
    w, u = q[..., :1], q[..., 1:]
    v = np.asarray(v, float)
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion wxyz (w >= 0) of rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    R = np.asarray(R, float)
    xyzw = Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat()
    q = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    return q.reshape(R.shape[:-2] + (4,))


def _rz(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, float)
    c, s, z, o = np.cos(a), np.sin(a), np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def _ry(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, float)
    c, s, z, o = np.cos(a), np.sin(a), np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def _quat_z(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, float)
    return np.stack([np.cos(a / 2), np.zeros_like(a), np.zeros_like(a), np.sin(a / 2)], -1)


def _rod(a, b, radius: float, rgba) -> Shape:
    """A cylinder from point a to point b (its axis z along b - a)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    L = float(np.linalg.norm(d))
    z = d / L
    x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return Shape("cylinder", (2 * radius, 2 * radius, L), tuple(0.5 * (a + b)), tuple(quat_from_matrix(R)), tuple(rgba))


# ---- reading a run ----

def _meta(run_dir: Path) -> dict:
    p = run_dir / "log" / "meta.json"
    if not p.is_file():
        raise RunError(f"{run_dir} is not a run directory: {p} is missing (write one with `deltaquad run`)")
    try:
        return json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise RunError(f"{p} is unreadable: {e}") from None


def _nonfinite_back(v):
    """The scenario as logged, with the non-finite numbers that scenario_to_dict wrote as
    text ('inf', '-inf', 'nan') turned back into floats."""
    if isinstance(v, dict):
        return {k: _nonfinite_back(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_nonfinite_back(x) for x in v]
    if isinstance(v, str) and v in ("inf", "-inf", "nan"):
        return float(v)
    return v


def _stream(run_dir: Path, name: str, required: bool = True) -> dict[str, np.ndarray] | None:
    try:
        return read_stream_numpy(run_dir, name)
    except FileNotFoundError:
        if required:
            raise RunError(f"{run_dir}: the log has no stream {name!r} (log/{name}/part-*.parquet)") from None
        return None


def _at(t_src: np.ndarray, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """x (N,) or (N,k) sampled at t_src, evaluated at t by linear interpolation (exact where the times match)."""
    if len(t_src) == len(t) and np.array_equal(t_src, t):
        return x
    if x.ndim == 1:
        return np.interp(t, t_src, x)
    return np.stack([np.interp(t, t_src, x[:, k]) for k in range(x.shape[1])], axis=1)


def rotor_angles(t: np.ndarray, omega: np.ndarray, spins: np.ndarray) -> np.ndarray:
    """Rotor spin angles [rad] (N, 4): spin_k times the trapezoidal integral of omega_k [rad/s]."""
    dt = np.diff(t)[:, None]
    ang = np.concatenate([np.zeros((1, omega.shape[1])), np.cumsum(0.5 * (omega[1:] + omega[:-1]) * dt, axis=0)])
    return ang * np.asarray(spins, float)[None, :]


def load_run(run_dir: str | Path) -> RunView:
    """Read ``run_dir`` (from ``deltaquad run``): frame tracks at the truth stream's times,
    shapes per frame, world shapes and the raw streams the viewers plot."""
    from ..sim.scenario import scenario_from_dict

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunError(f"run directory {run_dir} does not exist")
    meta = _meta(run_dir)
    sd = meta.get("scenario") or {}
    try:
        s = scenario_from_dict(_nonfinite_back(sd))
    except ValueError as e:
        raise RunError(f"{run_dir}/log/meta.json: scenario unreadable: {e}") from None
    truth = _stream(run_dir, "truth")
    motors = _stream(run_dir, "motors")
    arm_s = _stream(run_dir, "arm", required=False)
    t = truth["t"]
    if len(t) < 2:
        raise RunError(f"{run_dir}: the truth stream has {len(t)} rows; a replay needs at least 2")
    n = len(t)
    quad = s.vehicle
    pos = np.column_stack([truth["px"], truth["py"], truth["pz"]])
    quat = np.column_stack([truth["qw"], truth["qx"], truth["qy"], truth["qz"]])
    tracks = [Track("airframe", "world", t, pos, quat)]
    if len(motors["t"]):
        omega = _at(motors["t"], np.column_stack([motors[f"omega{k}"] for k in range(4)]), t)
    else:
        omega = np.zeros((n, 4))
    ang = rotor_angles(t, omega, quad.rotor_spins())
    rp = quad.rotor_positions()
    for k in range(4):
        tracks.append(Track(f"rotor_{k}", "airframe", t, np.repeat(rp[k][None], n, 0), _quat_z(ang[:, k])))
    one = np.repeat(np.array([[1.0, 0.0, 0.0, 0.0]]), n, 0)
    mount = np.asarray(quad.delta_mount_B, float)
    shapes: dict[str, list[Shape]] = {"airframe": _airframe_shapes(rp)}
    for k in range(4):
        shapes[f"rotor_{k}"] = _rotor_shapes(spin=quad.rotor_spins()[k])
    theta = np.column_stack([truth[f"arm{i}"] for i in range(3)]) if "arm0" in truth else None
    if s.arm in ("delta", "serial"):
        if theta is None:
            raise RunError(f"{run_dir}: the truth stream has no joint angles arm0..arm2")
        tracks.append(Track("arm_base", "airframe", t, np.repeat(mount[None], n, 0), one))
        arm_tr, arm_sh = arm_tracks(s.arm, t, theta)
        tracks += arm_tr
        shapes.update(arm_sh)
    elif s.arm != "none":
        raise RunError(f"{run_dir}: arm = {s.arm!r} is unknown (delta, serial or none)")
    if arm_s is not None and len(arm_s["t"]):
        ee = _at(arm_s["t"], np.column_stack([arm_s["ee_x"], arm_s["ee_y"], arm_s["ee_z"]]), t)
        if np.all(np.isfinite(ee)):
            tracks.append(Track("end_effector", "world", t, ee, one))
            shapes["end_effector"] = []
        if "payload_px" in arm_s:
            pp = np.column_stack([arm_s[f"payload_p{c}"] for c in "xyz"])
            pq = np.column_stack([arm_s[f"payload_q{c}"] for c in "wxyz"])
            if np.all(np.isfinite(pp)) and np.all(np.isfinite(pq)):
                tracks.append(Track("payload", "world", t, _at(arm_s["t"], pp, t), _at(arm_s["t"], pq, t)))
                shapes["payload"] = [Shape("sphere", (0.024, 0.024, 0.024), rgba=(0.9, 0.15, 0.15, 1))]
    streams = {"truth": truth, "motors": motors}
    if arm_s is not None:
        streams["arm"] = arm_s
    for name in ("telemetry", "battery", "servo", "control", "air", "imu", "estimate", "mocap", "radio"):
        st = _stream(run_dir, name, required=False)
        if st is not None:
            streams[name] = st
    world = meta.get("world") or [{"name": "floor", "kind": "box", "size": [10.0, 10.0, 0.02],
                                   "pos": [0.0, 0.0, -0.01], "quat": [1.0, 0.0, 0.0, 0.0],
                                   "rgba": [0.8, 0.8, 0.8, 1.0]}]
    return RunView(run_dir, sd, s.arm, tracks, shapes, list(world), streams, omega, float(quad.omega_max), s)


def arm_tracks(arm: str, t: np.ndarray, theta: np.ndarray) -> tuple[list[Track], dict[str, list[Shape]]]:
    """Frames of the arm's links below ``arm_base`` (frame D) from the joint angles
    ``theta`` (N,3) [rad] at times ``t``, and their shapes. Delta (reference
    DeltaGeometry): ``upper_arm_i`` at the hinge, R_z(phi_i) R_y(theta_i) (x along the arm);
    ``lower_link_i`` at the elbow, x along the rods to the platform joint, y along the
    hinge axis (its two rods at +-PARALLELOGRAM_WIDTH/2); ``platform`` at the forward
    kinematics, axes parallel to D. Serial arm (reference SerialArm): ``link_0`` yawed
    R_z(q_0) at the D origin, ``link_1`` at (0, 0, -shoulder_drop) turned R_y(q_1),
    ``link_2`` at (upper_link, 0, 0) turned R_y(q_2); the tool point is (fore_link, 0, 0)
    in ``link_2``."""
    from .. import DeltaGeometry, SerialArm, delta

    n = len(t)
    one = np.repeat(np.array([[1.0, 0.0, 0.0, 0.0]]), n, 0)
    tracks: list[Track] = []
    shapes: dict[str, list[Shape]] = {}
    if arm == "delta":
        g = DeltaGeometry()
        p_D = delta.forward_kinematics(g, theta, strict=False, check_limits=False)
        el = delta.elbows(g, theta)  # (N, 3, 3)
        shapes["arm_base"] = _delta_base_shapes(g)
        for i in range(3):
            R = _rz(np.full(n, PHI[i])) @ _ry(theta[:, i])
            hinge = _rz(PHI[i]) @ np.array([g.base_radius, 0.0, 0.0])
            tracks.append(Track(f"upper_arm_{i}", "arm_base", t, np.repeat(hinge[None], n, 0), quat_from_matrix(R)))
            shapes[f"upper_arm_{i}"] = [_rod((0, 0, 0), (g.upper_arm, 0, 0), 0.004, (0.15, 0.35, 0.8, 1))]
            joint = p_D + (_rz(PHI[i]) @ np.array([g.platform_radius, 0.0, 0.0]))[None]
            d = joint - el[:, i]
            x = d / np.linalg.norm(d, axis=1, keepdims=True)
            hinge_axis = _rz(PHI[i]) @ np.array([0.0, 1.0, 0.0])
            y = hinge_axis[None] - np.sum(x * hinge_axis, axis=1, keepdims=True) * x
            y /= np.linalg.norm(y, axis=1, keepdims=True)
            Rl = np.stack([x, y, np.cross(x, y)], axis=-1)
            tracks.append(Track(f"lower_link_{i}", "arm_base", t, el[:, i], quat_from_matrix(Rl)))
            w = PARALLELOGRAM_WIDTH / 2
            shapes[f"lower_link_{i}"] = [_rod((0, -w, 0), (g.lower_arm, -w, 0), 0.0025, (0.85, 0.55, 0.15, 1)),
                                         _rod((0, w, 0), (g.lower_arm, w, 0), 0.0025, (0.85, 0.55, 0.15, 1))]
        tracks.append(Track("platform", "arm_base", t, p_D, one))
        shapes["platform"] = [Shape("cylinder", (2 * g.platform_radius, 2 * g.platform_radius, 0.006),
                                    rgba=(0.2, 0.2, 0.25, 1))]
    else:
        sa = SerialArm(payload_mass=0.0)
        R0 = _rz(theta[:, 0])
        tracks.append(Track("link_0", "arm_base", t, np.zeros((n, 3)), quat_from_matrix(R0)))
        tracks.append(Track("link_1", "link_0", t, np.repeat([[0.0, 0.0, -sa.shoulder_drop]], n, 0),
                            quat_from_matrix(_ry(theta[:, 1]))))
        tracks.append(Track("link_2", "link_1", t, np.repeat([[sa.upper_link, 0.0, 0.0]], n, 0),
                            quat_from_matrix(_ry(theta[:, 2]))))
        shapes["arm_base"] = [Shape("box", (0.036, 0.05, 0.036), (0.0, 0.0, 0.018), rgba=(0.1, 0.1, 0.1, 1))]
        shapes["link_0"] = [_rod((0, 0, 0), (0, 0, -sa.shoulder_drop), 0.012, (0.15, 0.35, 0.8, 1))]
        shapes["link_1"] = [_rod((0, 0, 0), (sa.upper_link, 0, 0), 0.005, (0.15, 0.35, 0.8, 1))]
        shapes["link_2"] = [_rod((0, 0, 0), (sa.fore_link, 0, 0), 0.004, (0.85, 0.55, 0.15, 1))]
    return tracks, shapes


def _airframe_shapes(rp: np.ndarray) -> list[Shape]:
    out = [Shape("box", (0.09, 0.07, 0.035), rgba=(0.25, 0.25, 0.28, 1)),
           Shape("box", (0.03, 0.02, 0.01), (0.06, 0.0, 0.0), rgba=(0.9, 0.2, 0.2, 1))]  # nose: +x_B
    for k in range(4):
        out.append(_rod((0, 0, 0), rp[k], 0.008, (0.3, 0.3, 0.32, 1)))
        out.append(Shape("cylinder", (0.028, 0.028, 0.03), tuple(rp[k] - np.array([0, 0, 0.012])),
                         rgba=(0.15, 0.15, 0.15, 1)))
    return out


def _rotor_shapes(spin: float) -> list[Shape]:
    col = (0.1, 0.6, 0.9, 1) if spin > 0 else (0.95, 0.6, 0.1, 1)
    return [Shape("box", (2 * PROP_RADIUS, 0.014, 0.003), (0.0, 0.0, 0.006), rgba=col),
            Shape("cylinder", (2 * PROP_RADIUS, 2 * PROP_RADIUS, 0.002), (0.0, 0.0, 0.006),
                  rgba=col[:3] + (0.25,), role="disc")]


def _delta_base_shapes(g) -> list[Shape]:
    from ..inertia import RX24F_SIZE

    a, b, c = RX24F_SIZE
    out = [Shape("cylinder", (2 * (g.base_radius + 0.01), 2 * (g.base_radius + 0.01), 0.004), (0.0, 0.0, 0.002),
                 rgba=(0.35, 0.35, 0.4, 1))]
    for i in range(3):
        R = _rz(PHI[i])
        pos = R @ np.array([g.base_radius - a / 2, 0.0, c / 2])
        out.append(Shape("box", (a, b, c), tuple(pos), tuple(quat_from_matrix(R)), (0.1, 0.1, 0.1, 1)))
    return out
