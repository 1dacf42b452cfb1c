"""Thesis 6.1 (fig. 6.2-6.10): the stabilisation experiments in the full simulator.

The runs are data files ``scenarios/ch6/<figure>-<variant>.toml``, each runnable alone
with ``deltaquad run`` and written in the scenario language (docs/scenarios.md): they
name a base file (``_flight.toml``: the shared flight; ``_base_move.toml``: it plus the
base move) and override what differs. This module lists them (:data:`RUNS`), flies them
and computes their metrics from the logs (docs/ch6.md defines every metric).

Settle: every run first hovers ``trajectory.settle`` seconds (:data:`SETTLE`) with the arm
held at its start pose, so that every integrator of every controller has converged (a
trimmed hover, as the thesis' figures start from and a real flight experiment would);
then the experiment's clock starts. The times in the files (the move at t = 2 s, the
duration) are experiment time t = t_sim - SETTLE, and so are the metrics and figures.

The base move (thesis 6.1.1, ``_base_move.toml``): hover at 1 m; at t = 2 s the Delta
platform moves from 80 mm lateral offset (+y of D, parallel to B) to directly below the
centre of mass, ``MOVE_START`` -> ``MOVE_END``, minimum jerk over ``MOVE_DURATION`` = 0.5 s
(:func:`deltaquad.trajectory.min_jerk`; peak speed 1.875 d/T = 0.30 m/s, peak acceleration
5.77 d/T^2 = 1.85 m/s^2, far inside the RX-24F's rate limit). The constants below are
read from that file, so the files stay the one definition of the experiment.

AXIS: a +y platform move puts its reaction torque about body x, which is ROLL in our
frames (B: x forward, y left, z up). The thesis calls that axis "pitch" in its own
frame. Metric names keep their true meaning (``*_pitch_*`` = about body y,
``*_roll_*`` = about body x); ``*_excited_axis_*`` is the axis the move excites (roll for
the base move, the tilt magnitude for the multi-axis run of 6.9) and is what the
targets use.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from deltaquad.scenarios import find
from deltaquad.sim.scenario import load_scenario
from deltaquad.trajectory import min_jerk  # noqa: F401  (the one minimum-jerk implementation, re-exported)

SCENARIO_DIR = find("ch6")  # the shipped scenarios/ch6 (in a checkout: the repository's)


@lru_cache(maxsize=None)
def _file(name: str):
    return load_scenario(SCENARIO_DIR / f"{name}.toml")


_BASE = _file("_base_move")
_MOVE = _BASE.trajectory.arm.segments[0]
MOVE_START = tuple(float(v) for v in _BASE.trajectory.arm.start)   # m, in D: 80 mm lateral offset (thesis 6.1.1)
MOVE_END = tuple(float(v) for v in _MOVE.end)                       # m, in D: below the centre of mass
SETTLE = _BASE.trajectory.settle   # s of sim time hovering before the experiment's t = 0 (docs/ch6.md)
MOVE_T0 = _MOVE.t0                 # s, experiment time: hover first (thesis fig. 6.3-6.8: the move at 2 s)
MOVE_DURATION = _MOVE.duration     # s: minimum-jerk duration (our choice, docs/ch6.md)
DURATION = _BASE.duration          # s of experiment time: 2 s hover, the move, 3.5 s to recover
QUICK_DURATION = 4.0               # s of experiment time, --quick: 2 s hover, the move, 1.5 s after (same SETTLE)
HOVER_W = tuple(float(v) for v in _BASE.trajectory.position.start)  # m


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
# the servo lag), the payload estimated and fed into the CTF model, and the position loop holding
# the vehicle's centre of mass through the arm's move (controller.com_hold). The reaction force
# into the position loop (controller.force_ff) is not in it: measured harmful (docs/ch6.md).
NEW_CONTROLLER = ("preview", "servo_feedback", "payload_estimate", "com_hold")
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

def _path_file(path: str) -> str:
    return {"base": "_base_move", "multi": "6.9-ctf_l1"}[path]


def segments(path: str) -> list[tuple[np.ndarray, np.ndarray, float, float]]:
    """The move as (p0, p1, t0, T) minimum-jerk segments (t0 in experiment time), from its file."""
    tr = _file(_path_file(path)).trajectory.arm
    return [(p0, np.asarray(sg.end), sg.t0, sg.duration) for sg, p0 in zip(tr.segments, tr.values_at_starts())]


def platform_reference(path: str, t: np.ndarray):
    """Commanded platform p, v, a in D (N,3) at experiment times t (before 0: the start pose)."""
    return _file(_path_file(path)).trajectory.arm.sample(np.asarray(t, float))


def serial_arm():
    """The fair serial arm of 6.7 (deltaquad.SerialArm.reference(): same three RX-24F, elbow servo on the arm)."""
    from deltaquad import DeltaInertia, SerialArm

    return SerialArm.reference(DeltaInertia(payload_mass=0.025))


# ------------------------------------------------------------------ running

def scenario(run: Run, quick: bool = False, overrides: tuple[str, ...] = ()):
    """The run's scenario (from its file; ``quick``: ``duration = QUICK_DURATION`` of experiment time)."""
    ov = list(overrides) + ([f"duration={QUICK_DURATION!r}"] if quick else [])
    return load_scenario(run.file, ov)


def fly_run(run: Run, out: Path, *, quick: bool = False) -> dict:
    """Fly one run into ``out`` (the runner's log and metrics.json); returns the runner's metrics."""
    from deltaquad.sim.runner import run_scenario

    return run_scenario(scenario(run, quick), out, overwrite=True)  # the study's own run directory

