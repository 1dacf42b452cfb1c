"""``deltaquad animate RUN_DIR --out run.mp4|run.gif``: a run rendered offscreen.

Renderer: MuJoCo's own (``mujoco.Renderer``) on the run's scene, rebuilt from the
scenario (``build_model``) with the world's boxes recorded in the run's meta.json,
when an offscreen OpenGL context exists: ``MUJOCO_GL=egl`` (Mesa's EGL, llvmpipe on a
machine without a GPU) or ``osmesa``; the variable is tried in that order unless it
is set. Each frame sets the model's configuration from the log: the airframe's free
joint from the truth pose, the Delta's joints from the logged servo angles with the
loop closed for the platform at the forward kinematics (``delta_home_qpos``), the serial
arm's joints directly, the payload from its logged pose. The rotors, which the MJCF has
only as sites, are drawn as extra discs with a blade turning at the replay's visual
rate. A tracking camera follows the airframe. Without an OpenGL context the frames are
drawn with matplotlib (3D lines of the same bodies).

Frames are the log's samples nearest to ``start + k * speed / fps``; MP4 is written by
the ffmpeg binary of ``imageio-ffmpeg``, GIF by Pillow.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .poses import RunError, RunView, load_run, quat_rotate
from .replay import ROTOR_VISUAL_SCALE


BACKGROUND = (221, 227, 234)  # RGB of empty background pixels (the replay page's)


@dataclass(frozen=True)
class Animation:
    path: Path
    frames: int
    renderer: str  # "mujoco-egl", "mujoco-osmesa" or "matplotlib"
    pixel_std: float  # standard deviation of the first frame's pixels (blank frames: ~0)


def frame_times(t: np.ndarray, fps: float, speed: float, start: float | None, end: float | None) -> np.ndarray:
    """Indices of the log rows shown: nearest to start + k speed / fps, k = 0, 1, ..."""
    for name, v in (("fps", fps), ("speed", speed)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v} is invalid: must be finite and > 0")
    a = t[0] if start is None else float(start)
    b = t[-1] if end is None else float(end)
    if not (t[0] <= a < b <= t[-1] + 1e-9):
        raise ValueError(f"start/end = {a:g}/{b:g} s are invalid: need {t[0]:g} <= start < end <= {t[-1]:g} s")
    ts = np.arange(a, b + 1e-9, speed / fps)
    return np.clip(np.searchsorted(t, ts), 0, len(t) - 1)


def _mujoco_in_child(run_dir: Path, out: Path, fps: float, speed: float, width: int, height: int,
                     start: float | None, end: float | None) -> tuple[Animation | None, str]:
    """Render with MuJoCo in a child process per offscreen backend (MuJoCo picks its GL
    backend from MUJOCO_GL when it is first imported, and a broken backend can abort the
    interpreter). Returns the animation, or None and the reason."""
    import subprocess
    import sys

    order = [os.environ["MUJOCO_GL"]] if os.environ.get("MUJOCO_GL") else ["egl", "osmesa"]
    args = json.dumps({"run_dir": str(run_dir), "out": str(out), "fps": fps, "speed": speed, "width": width,
                       "height": height, "start": start, "end": end})
    reasons = []
    for gl in order:
        env = dict(os.environ, MUJOCO_GL=gl, PYOPENGL_PLATFORM=gl)
        try:
            r = subprocess.run([sys.executable, "-m", "deltaquad.viz.animate", args], env=env, capture_output=True,
                               text=True, timeout=3600)
        except (OSError, subprocess.TimeoutExpired) as e:
            reasons.append(f"{gl}: {e}")
            continue
        if r.returncode == 0 and r.stdout.strip():
            res = json.loads(r.stdout.strip().splitlines()[-1])
            return Animation(Path(res["path"]), res["frames"], f"mujoco-{gl}", res["pixel_std"]), ""
        if r.returncode == 3:  # the run itself is unreadable: no backend helps
            raise RunError(r.stderr.strip().splitlines()[-1] if r.stderr.strip() else "run unreadable")
        tail = (r.stderr.strip().splitlines() or ["exit code " + str(r.returncode)])[-1]
        reasons.append(f"{gl}: {tail}")
    return None, "; ".join(reasons)


def _scene_model(run: RunView):
    from ..sim.plant import build_model

    s = run.spec
    boxes = []
    for w in run.world:
        if w.get("kind") == "box" and w.get("name") != "floor" and w.get("quat", [1, 0, 0, 0]) == [1.0, 0.0, 0.0, 0.0]:
            c, h = np.asarray(w["pos"], float), 0.5 * np.asarray(w["size"], float)
            boxes.append((w["name"], c - h, c + h))
    if s.arm == "none":
        return build_model(s), s
    return build_model(s, boxes=boxes), s


def _qpos_setter(model, run: RunView, s):
    """A function k -> qpos at truth row k, from the log."""
    import mujoco

    from .. import DeltaGeometry
    from ..sim.mjcf import delta_home_qpos

    air = run.track("airframe")
    truth = run.streams["truth"]
    theta = np.column_stack([truth[f"arm{i}"] for i in range(3)]) if "arm0" in truth else None
    ja = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "airframe")
    adr = int(model.jnt_qposadr[ja]) if ja >= 0 else 0
    jp = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "payload")
    pay = None
    try:
        pay = run.track("payload")
    except KeyError:
        pass
    arm_adr = []
    if s.arm == "delta":
        for j in range(model.njnt):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or ""
            if name.startswith(("theta_", "elbow_", "platform_")):
                arm_adr.append(int(model.jnt_qposadr[j]))
        g = DeltaGeometry()
        from .. import delta

        p_D = delta.forward_kinematics(g, theta, strict=False, check_limits=False)
    elif s.arm == "serial":
        arm_adr = [int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"q_{i}")]) for i in range(3)]

    def qpos(k: int) -> np.ndarray:
        if s.arm == "delta" and np.all(np.isfinite(p_D[k])):
            q = delta_home_qpos(model, g, p_D[k], theta[k])
            out = model.qpos0.copy()
            out[arm_adr] = q[arm_adr]
        else:
            out = model.qpos0.copy()
            if s.arm == "serial":
                out[arm_adr] = theta[k]
        out[adr:adr + 3] = air.p[k]
        out[adr + 3:adr + 7] = air.q[k]
        if jp >= 0 and pay is not None:
            a = int(model.jnt_qposadr[jp])
            out[a:a + 3] = pay.p[k]
            out[a + 3:a + 7] = pay.q[k]
        return out

    return qpos


def _render_mujoco(run: RunView, idx: np.ndarray, width: int, height: int) -> list[np.ndarray]:
    import mujoco

    model, s = _scene_model(run)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    data = mujoco.MjData(model)
    qpos = _qpos_setter(model, run, s)
    renderer = mujoco.Renderer(model, height, width)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "airframe")
    cam.distance, cam.azimuth, cam.elevation = 0.9, 135.0, -18.0
    t = run.track("airframe").t
    rotors = [run.track(f"rotor_{k}") for k in range(4)]
    omega = run.rotor_omega
    from ..vehicle import QuadParams
    from .poses import rotor_angles

    vis_ang = rotor_angles(t, omega * ROTOR_VISUAL_SCALE, QuadParams.rotor_spins()) if omega is not None else None
    world = []
    kinds = {"box": mujoco.mjtGeom.mjGEOM_BOX, "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
             "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER}
    for w in run.world:
        full = np.asarray(w["size"], float)
        size = {"box": full / 2, "sphere": full / 2, "cylinder": np.array([full[0] / 2, full[2] / 2, 0.0])}[w["kind"]]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, np.asarray(w["quat"], float))
        rgba = np.asarray(w["rgba"], float)
        if w.get("name") == "floor":
            rgba = np.array([0.78, 0.8, 0.82, 1.0])
        world.append((kinds[w["kind"]], size, np.asarray(w["pos"], float), R, rgba.astype(np.float32),
                      0.25 if w.get("name") == "floor" else 0.2))
    frames = []
    for k in idx:
        data.qpos[:] = qpos(int(k))
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        renderer.update_scene(data, camera=cam)
        scn = renderer.scene
        for w in world:  # the world's shapes as recorded (the MJCF's floor and obstacles are collision geoms, hidden)
            if scn.ngeom >= scn.maxgeom:
                break
            mujoco.mjv_initGeom(scn.geoms[scn.ngeom], *w[:5])
            scn.geoms[scn.ngeom].emission = w[5]  # the scene's one spotlight leaves wide surfaces dark
            scn.ngeom += 1
        R_WB = data.xmat[cam.trackbodyid].reshape(3, 3)
        for j, tr in enumerate(rotors):
            if scn.ngeom + 2 > scn.maxgeom:
                break
            c = data.xpos[cam.trackbodyid] + R_WB @ tr.p[k] + R_WB[:, 2] * 0.006
            a = vis_ang[k, j] if vis_ang is not None else 0.0
            Rb = R_WB @ np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
            col = np.array([0.1, 0.6, 0.9, 1.0]) if QuadParams.rotor_spins()[j] > 0 else np.array([0.95, 0.6, 0.1, 1.0])
            mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_BOX, np.array([0.0889, 0.007, 0.0015]),
                                c, Rb.ravel(), col.astype(np.float32))
            scn.ngeom += 1
            disc = col.copy()
            disc[3] = 0.1 + 0.4 * min(1.0, float(omega[k, j]) / run.omega_max) if omega is not None else 0.2
            mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_CYLINDER, np.array([0.0889, 0.001, 0.0]),
                                c, R_WB.ravel(), disc.astype(np.float32))
            scn.ngeom += 1
        img = renderer.render().copy()
        img[np.all(img == 0, axis=-1)] = BACKGROUND  # the scene has no skybox: its empty background renders black
        frames.append(_stamp_time(img, float(t[k])))
    renderer.close()
    return frames


def _stamp_time(img: np.ndarray, t: float) -> np.ndarray:
    from PIL import Image, ImageDraw

    im = Image.fromarray(img)
    d = ImageDraw.Draw(im)
    d.rectangle([4, 4, 120, 22], fill=(255, 255, 255))
    d.text((8, 7), f"t = {t:7.3f} s", fill=(0, 0, 0))
    return np.asarray(im)


def _render_matplotlib(run: RunView, idx: np.ndarray, width: int, height: int) -> list[np.ndarray]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t = run.track("airframe").t
    pw = run.track("airframe").p
    names = [tr.name for tr in run.tracks]
    poses = {n: run.world_pose(n) for n in names}
    frames = []
    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)  # no pyplot: no backend to choose
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    for k in idx:
        ax.cla()
        for n, shapes in run.shapes.items():
            if n not in poses:
                continue
            P, Q = poses[n]
            for s in shapes:
                if s.kind != "cylinder" or s.role:
                    continue
                axis = quat_rotate(np.asarray(s.quat), np.array([0.0, 0.0, s.size[2] / 2]))
                a = np.asarray(s.pos) - axis
                b = np.asarray(s.pos) + axis
                A = P[k] + quat_rotate(Q[k], a)
                B = P[k] + quat_rotate(Q[k], b)
                ax.plot(*np.column_stack([A, B]), color=s.rgba[:3], lw=2)
        ax.plot(*pw[:k + 1].T, color="tab:blue", lw=0.8)
        c = pw[k]
        ax.set_xlim(c[0] - 0.4, c[0] + 0.4)
        ax.set_ylim(c[1] - 0.4, c[1] + 0.4)
        ax.set_zlim(c[2] - 0.5, c[2] + 0.3)
        ax.set_title(f"t = {t[k]:.3f} s")
        canvas.draw()
        frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    return frames


def _write(frames: list[np.ndarray], out: Path, fps: float) -> None:
    suffix = out.suffix.lower()
    if suffix == ".gif":
        from PIL import Image

        ims = [Image.fromarray(f).convert("P", palette=Image.Palette.ADAPTIVE, colors=128) for f in frames]
        ims[0].save(out, save_all=True, append_images=ims[1:], duration=int(round(1000 / fps)), loop=0,
                    optimize=False)
    elif suffix == ".mp4":
        import imageio_ffmpeg

        h, w = frames[0].shape[:2]
        gen = imageio_ffmpeg.write_frames(str(out), (w, h), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                          macro_block_size=2, ffmpeg_log_level="error")
        gen.send(None)
        for f in frames:
            gen.send(np.ascontiguousarray(f))
        gen.close()
    else:
        raise ValueError(f"--out {out} is invalid: the file must end in .mp4 or .gif")


def animate(run_dir: str | Path, out: str | Path, *, fps: float = 25.0, speed: float = 1.0, width: int = 640,
            height: int = 480, start: float | None = None, end: float | None = None,
            renderer: str = "auto") -> Animation:
    """Render ``run_dir`` into ``out`` (.mp4 or .gif). ``renderer``: 'auto' (MuJoCo if an
    offscreen GL context exists, else matplotlib), 'mujoco' or 'matplotlib'."""
    out = Path(out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"--out {out} is invalid: the file must end in .mp4 or .gif")
    for name, v in (("width", width), ("height", height)):
        if not (16 <= int(v) <= 4096):
            raise ValueError(f"{name} = {v} px is invalid: must be within 16..4096")
    if renderer not in ("auto", "mujoco", "matplotlib"):
        raise ValueError(f"renderer = {renderer!r} is invalid: 'auto', 'mujoco' or 'matplotlib'")
    run = load_run(run_dir)
    idx = frame_times(run.track("airframe").t, fps, speed, start, end)
    if renderer in ("auto", "mujoco"):
        res, why = _mujoco_in_child(Path(run_dir), out, fps, speed, int(width), int(height), start, end)
        if res is not None:
            return res
        if renderer == "mujoco":
            raise RunError(f"MuJoCo's offscreen renderer is unavailable ({why})")
    frames = _render_matplotlib(run, idx, int(width), int(height))
    name = "matplotlib"
    out.parent.mkdir(parents=True, exist_ok=True)
    _write(frames, out, fps)
    return Animation(out, len(frames), name, float(np.std(frames[0])))


def _child(argv: list[str]) -> int:
    """Child process of :func:`_mujoco_in_child`: render with MuJoCo, print the result as JSON."""
    import sys

    a = json.loads(argv[0])
    try:
        run = load_run(a["run_dir"])
        idx = frame_times(run.track("airframe").t, a["fps"], a["speed"], a["start"], a["end"])
    except (RunError, ValueError) as e:
        print(e, file=sys.stderr)
        return 3
    frames = _render_mujoco(run, idx, int(a["width"]), int(a["height"]))
    out = Path(a["out"])
    out.parent.mkdir(parents=True, exist_ok=True)
    _write(frames, out, a["fps"])
    print(json.dumps({"path": str(out), "frames": len(frames), "pixel_std": float(np.std(frames[0]))}))
    return 0


__all__ = ["animate", "Animation", "frame_times"]

if __name__ == "__main__":
    import sys

    sys.exit(_child(sys.argv[1:]))
