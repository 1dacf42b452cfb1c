"""Thesis 6.1 (fig. 6.2-6.10): the stabilisation experiments in the full simulator.

The runs are data files ``scenarios/ch6/<figure>-<variant>.toml`` (written by
:func:`write_scenarios` from :data:`RUNS`; a test checks that the files in the tree are
what it writes), each runnable alone with ``deltaquad run``. This module runs them and
computes their metrics from the logs (docs/ch6.md defines every metric).

SETTLE: every run first hovers ``SETTLE`` seconds with the arm held at its start pose, so
that every integrator of every controller has converged (a trimmed hover, as the thesis'
figures start from and a real flight experiment would); then the experiment's clock starts.
All times below (``MOVE_T0``, ``DURATION``, the segments) are EXPERIMENT time
t_exp = t_sim - SETTLE; the scenario files are in sim time (waypoints shifted by SETTLE,
``duration = SETTLE + DURATION``), and the metrics and figures use t_exp in [0, DURATION].

The base move (thesis 6.1.1): hover at 1 m; at t_exp = 2 s the Delta platform moves from
80 mm lateral offset (+y of D, parallel to B) to directly below the centre of mass,
``MOVE_START`` -> ``MOVE_END``, on a minimum-jerk profile of ``MOVE_DURATION`` = 0.5 s
(p(s) = p0 + (p1 - p0)(10 s^3 - 15 s^4 + 6 s^5), s = (t - t0)/T; peak speed
1.875 d/T = 0.30 m/s, peak acceleration 5.77 d/T^2 = 1.85 m/s^2, far inside the RX-24F's
rate limit). The setpoint is sampled every 10 ms into waypoints (the plant interpolates
linearly between them).

AXIS: a +y platform move puts its reaction torque about body x, which is ROLL in our
frames (B: x forward, y left, z up). The thesis calls that axis "pitch" in its own
frame. Metric names keep their true meaning (``*_pitch_*`` = about body y,
``*_roll_*`` = about body x); ``*_excited_axis_*`` is the axis the move excites (roll for
the base move, the tilt magnitude for the multi-axis run of 6.9) and is what the
targets use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from deltaquad.scenarios import find

MOVE_START = (0.0, 0.08, -0.18)   # m, in D: 80 mm lateral offset (thesis 6.1.1)
MOVE_END = (0.0, 0.0, -0.18)      # m, in D: below the centre of mass (the Delta's rest height)
SETTLE = 15.0                     # s of sim time hovering before the experiment's t = 0 (docs/ch6.md:
                                  # 5 time constants of the slowest closed-loop mode, the baseline's
                                  # attitude-integrator mode at -0.33 1/s: e^-5 < 1 %)
MOVE_T0 = 2.0                     # s, experiment time: hover first (thesis fig. 6.3-6.8: the move at 2 s)
MOVE_DURATION = 0.5               # s: minimum-jerk duration (our choice, docs/ch6.md)
DURATION = 6.0                    # s of experiment time: 2 s hover, the move, 3.5 s settle
QUICK_DURATION = 4.0              # s of experiment time, --quick: 2 s hover, the move, 1.5 s after (same SETTLE)
SAMPLE_DT = 0.01                  # s: waypoint spacing during a move
HOVER_W = (0.0, 0.0, 1.0)         # m

# Thesis 6.1.5 / fig. 6.9: a multi-axis path using all three Delta DoF (x, y and z),
# exciting roll and pitch: (segment end point in D [m], duration [s]), starting at MOVE_START at MOVE_T0.
MULTI_AXIS = (((0.04, -0.04, -0.22), 0.6), ((-0.04, 0.03, -0.15), 0.6), ((0.0, 0.0, -0.18), 0.5))

SCENARIO_DIR = find("ch6")  # the shipped scenarios/ch6 (in a checkout: the repository's)


@dataclass(frozen=True)
class Run:
    """One flown run of thesis 6.1 (one scenario file)."""

    figure: str            # "6.3" ... "6.9"
    variant: str           # "baseline", "ctf", "ctf_l1", "parallel", "serial"
    title: str             # the thesis' figure title
    ctf: bool
    l1: bool
    payload: float         # kg, unknown to the controller
    noise: bool            # sensor noise (and latency) on
    arm: str = "delta"
    path: str = "base"     # "base" (6.1.1 move) or "multi" (6.1.5)
    notes: tuple = field(default=())
    switches: tuple = ()   # extra [controller] booleans on (NEW_CONTROLLER: preview, servo_feedback, ...)
    ideal: bool = False    # [servo] ideal = true: the thesis' assumption, the joints follow the goal

    @property
    def key(self) -> str:
        return f"{self.figure}/{self.variant}"

    @property
    def file(self) -> Path:
        return SCENARIO_DIR / f"{self.figure}-{self.variant}.toml"

    @property
    def kind(self) -> str:
        """The scenario's ``controller.kind``."""
        return {(False, False): "baseline", (True, False): "ctf", (True, True): "ctf_l1"}[(self.ctf, self.l1)]

    @property
    def excited_axis(self) -> str:
        return "tilt" if self.path == "multi" else "roll"


_T = {
    "6.3": "Simulation: baseline versus CTF, no payload",
    "6.4": "Simulation: baseline versus CTF, 25g payload",
    "6.5": "Simulation: baseline versus CTF versus L1-augmented, 25g payload",
    "6.6": "Simulation with sensor noise: baseline versus CTF versus L1-augmented, 25g payload",
    "6.7": "Torque profile: all controllers engaged, parallel versus serial-type, 25g payload",
    "6.8": "Simulation: all controllers engaged, parallel versus serial-type, 25g payload",
    "6.9": "Simulation scenario kinematic trajectories for multi-axis manipulation",
    "6.10": "Simulation with sensor noise: all controllers engaged, multi-axis trajectory, 25g payload",
    "6.2": "Simulation scenario kinematic trajectories",
}
TITLES = _T

_CTRL = {"baseline": (False, False), "ctf": (True, False), "ctf_l1": (True, True)}

# The controller past the thesis' (docs/control.md, "Servo-aware, previewed feedforward"): the
# CTF's servo model identified on the RX-24F and corrected by the present positions, the arm
# reference previewed (the feedforward evaluated ahead by the rotor lag, the servo goal ahead by
# the servo lag), the payload estimated and fed into the CTF model. The reaction force into the
# position loop (controller.force_ff) is not in it: measured harmful (docs/ch6.md).
NEW_CONTROLLER = ("preview", "servo_feedback", "payload_estimate")
# Keys of the runs past the thesis (the report puts them beside the thesis-faithful ones).
NEW_KEYS = ("6.3/ctf_preview", "6.5/ctf_l1_preview", "6.6/ctf_l1_preview", "6.9/ctf_l1_preview")
IDEAL_KEYS = ("6.5/ctf_l1_ideal", "6.7/parallel_ideal", "6.7/serial_ideal")


def _runs() -> tuple[Run, ...]:
    r = []
    for v in ("baseline", "ctf"):
        r.append(Run("6.3", v, _T["6.3"], *_CTRL[v], payload=0.0, noise=False))
    for v in ("baseline", "ctf"):
        r.append(Run("6.4", v, _T["6.4"], *_CTRL[v], payload=0.025, noise=False))
    for v in ("baseline", "ctf", "ctf_l1"):
        r.append(Run("6.5", v, _T["6.5"], *_CTRL[v], payload=0.025, noise=False))
    for v in ("baseline", "ctf", "ctf_l1"):
        r.append(Run("6.6", v, _T["6.6"], *_CTRL[v], payload=0.025, noise=True))
    r.append(Run("6.7", "parallel", _T["6.7"], True, True, payload=0.025, noise=False))
    r.append(Run("6.7", "serial", _T["6.7"], True, True, payload=0.025, noise=False, arm="serial"))
    r.append(Run("6.9", "ctf_l1", _T["6.10"], True, True, payload=0.025, noise=True, path="multi"))
    # past the thesis: the same experiments with the servo-aware, previewed feedforward
    nc = NEW_CONTROLLER
    r.append(Run("6.3", "ctf_preview", _T["6.3"], True, False, payload=0.0, noise=False, switches=nc))
    r.append(Run("6.5", "ctf_l1_preview", _T["6.5"], True, True, payload=0.025, noise=False, switches=nc))
    r.append(Run("6.6", "ctf_l1_preview", _T["6.6"], True, True, payload=0.025, noise=True, switches=nc))
    r.append(Run("6.9", "ctf_l1_preview", _T["6.10"], True, True, payload=0.025, noise=True, path="multi",
                 switches=nc))
    # the thesis' own assumption: the thesis' controller with ideal servos
    r.append(Run("6.5", "ctf_l1_ideal", _T["6.5"], True, True, payload=0.025, noise=False, ideal=True))
    r.append(Run("6.7", "parallel_ideal", _T["6.7"], True, True, payload=0.025, noise=False, ideal=True))
    r.append(Run("6.7", "serial_ideal", _T["6.7"], True, True, payload=0.025, noise=False, arm="serial",
                 ideal=True))
    return tuple(r)


RUNS: tuple[Run, ...] = _runs()
RUN_BY_KEY = {r.key: r for r in RUNS}


# ------------------------------------------------------------------ trajectories

def min_jerk(p0, p1, T: float, t: np.ndarray):
    """Minimum-jerk p, v, a (N,3) from p0 to p1 over T at times t (relative to the start)."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    s = np.clip(np.asarray(t, float) / T, 0.0, 1.0)[:, None]
    inside = ((t >= 0) & (t <= T))[:, None]
    d = p1 - p0
    p = p0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    v = np.where(inside, d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T, 0.0)
    a = np.where(inside, d * (60 * s - 180 * s**2 + 120 * s**3) / T**2, 0.0)
    return p, v, a


def segments(path: str) -> list[tuple[np.ndarray, np.ndarray, float, float]]:
    """The move as (p0, p1, t0, T) minimum-jerk segments (t0 in experiment time)."""
    if path == "base":
        return [(np.array(MOVE_START), np.array(MOVE_END), MOVE_T0, MOVE_DURATION)]
    out, p, t = [], np.array(MOVE_START), MOVE_T0
    for q, T in MULTI_AXIS:
        out.append((p, np.array(q), t, T))
        p, t = np.array(q), t + T
    return out


def platform_reference(path: str, t: np.ndarray):
    """Commanded platform p, v, a in D (N,3) at experiment times t (before 0: the start pose)."""
    t = np.asarray(t, float)
    segs = segments(path)
    p = np.tile(segs[0][0], (len(t), 1))
    v, a = np.zeros_like(p), np.zeros_like(p)
    for p0, p1, t0, T in segs:
        pp, vv, aa = min_jerk(p0, p1, T, t - t0)
        m = t >= t0
        p[m], v[m], a[m] = pp[m], vv[m], aa[m]
    return p, v, a


def _waypoint_times(path: str) -> np.ndarray:
    """Waypoint times in experiment time (the first, -SETTLE, is the sim's t = 0)."""
    segs = segments(path)
    ts = [-SETTLE]
    for _, _, t0, T in segs:
        n = int(round(T / SAMPLE_DT))
        ts += list(t0 + T * np.arange(n + 1) / n)
    return np.unique(np.round(ts, 6))


def serial_arm():
    """The fair serial arm of 6.7 (deltaquad.SerialArm.reference(): same three RX-24F, elbow servo on the arm)."""
    from deltaquad import DeltaInertia, SerialArm

    return SerialArm.reference(DeltaInertia(payload_mass=0.025))


def arm_setpoints(run: Run, t: np.ndarray) -> np.ndarray:
    """Arm waypoints: the platform in D for the Delta, joint angles for the serial arm (its IK)."""
    from deltaquad import serial

    p, _, _ = platform_reference(run.path, t)
    if run.arm == "serial":
        return serial.inverse_kinematics(serial_arm(), p, yaw_hint=math.pi / 2)
    return p


# ------------------------------------------------------------------ scenario files

def _f(x: float) -> str:
    return f"{x:.6g}" if x != 0 else "0.0"


def scenario_text(run: Run) -> str:
    """The TOML of one run (written to scenarios/ch6/ by :func:`write_scenarios`)."""
    t = _waypoint_times(run.path)
    arm = arm_setpoints(run, t)
    ctrl = {(False, False): "baseline PI/PID cascade only", (True, False): "baseline + CTF",
            (True, True): "baseline + CTF + L1"}[(run.ctf, run.l1)]
    if run.switches:
        ctrl += " with " + ", ".join(run.switches).replace("_", " ") + " (past the thesis)"
    if run.ideal:
        ctrl += "; ideal servos (the thesis' assumption)"
    move = ("the base move (thesis 6.1.1): platform (0, 80, -180) mm -> (0, 0, -180) mm in D, minimum jerk, "
            f"{MOVE_DURATION:g} s from experiment time t = {MOVE_T0:g} s" if run.path == "base" else
            "the multi-axis path of thesis 6.1.5 (all three Delta DoF; deltaquad.studies.stabilisation.runs.MULTI_AXIS), from "
            f"experiment time t = {MOVE_T0:g} s")
    lines = [
        f"# Thesis fig. {run.figure} ({run.variant}): \"{run.title}\".",
        "# Written by deltaquad.studies.stabilisation.runs.write_scenarios(); do not edit by hand (a test compares).",
        f"# Move: {move}.",
        f"# Settle: {SETTLE:g} s of hover with the arm at its start pose first (the controllers' integrators "
        f"converge); experiment time t_exp = t - {SETTLE:g} s, the move at sim t = {SETTLE + MOVE_T0:g} s.",
        f"# Controller: {ctrl}. Payload {run.payload * 1e3:g} g, unknown to the controller. "
        f"Sensor noise {'on' if run.noise else 'off (the controller sees the true state)'}. Still air.",
        f"# Run alone: deltaquad run {run.file.relative_to(SCENARIO_DIR.parent.parent)} --out out/ch6/"
        f"{run.figure}-{run.variant}",
    ]
    if run.arm == "serial":
        lines.append("# Serial arm (deltaquad.SerialArm.reference(), elbow servo on the arm): arm waypoints are its "
                     "joint angles (yaw, shoulder, elbow) [rad], the inverse kinematics of the same platform path.")
    lines += [
        f'name = "ch6-{run.figure}-{run.variant}"',
        f"duration = {SETTLE + DURATION:g}",
        "seed = 1",
        f'arm = "{run.arm}"',
        "",
        "[physics]",
        "timestep = 0.001",
        "",
        "[rates]",
        "control_hz = 500.0",
        "",
        "[controller]",
        f'kind = "{run.kind}"',
        'impl = "cpp"            # the core FlightController in the C++ loop',
        'ctf_model = "full"      # the CTF on the full Delta dynamics',
        "position = true",
        *[f"{s} = true" for s in run.switches],
        "",
        *(["[servo]", "ideal = true", ""] if run.ideal else []),
        "[initial]",
        f"position = [{', '.join(_f(x) for x in HOVER_W)}]",
        "",
        "[payload]",
        f"mass = {_f(run.payload)}",
        "",
        "[wind]",
        "mean = [0.0, 0.0, 0.0]",
        "sigma = [0.0, 0.0, 0.0]",
        "",
        "[sensors]",
        f"perfect = {str(not run.noise).lower()}",
        "",
    ]
    for ti, a in zip(t, arm):
        lines += ["[[setpoint.waypoints]]", f"t = {ti + SETTLE:.6g}", f"position = [{', '.join(_f(x) for x in HOVER_W)}]",
                  "yaw = 0.0", f"arm = [{', '.join(_f(float(x)) for x in a)}]", ""]
    return "\n".join(lines)


def write_scenarios(directory: Path | None = None) -> list[Path]:
    """(Re)write scenarios/ch6/*.toml from :data:`RUNS`."""
    d = Path(directory) if directory is not None else SCENARIO_DIR
    d.mkdir(parents=True, exist_ok=True)
    files = []
    for r in RUNS:
        f = d / r.file.name
        f.write_text(scenario_text(r))
        files.append(f)
    return files


# ------------------------------------------------------------------ running

def scenario(run: Run, quick: bool = False, overrides: tuple[str, ...] = ()):
    """The run's scenario (from its file; ``quick``: ``duration = SETTLE + QUICK_DURATION``)."""
    from deltaquad.sim.scenario import load_scenario

    ov = list(overrides) + ([f"duration={SETTLE + QUICK_DURATION!r}"] if quick else [])
    return load_scenario(run.file, ov)


def fly_run(run: Run, out: Path, *, quick: bool = False) -> dict:
    """Fly one run into ``out`` (the runner's log and metrics.json); returns the runner's metrics."""
    from deltaquad.sim.runner import run_scenario

    return run_scenario(scenario(run, quick), out)


if __name__ == "__main__":
    for f in write_scenarios():
        print(f)
