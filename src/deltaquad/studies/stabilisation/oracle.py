"""The limit of feedforward with these rotors: the oracle run of thesis 6.5.

A first run (the 6.5 scenario) is flown and its truth log gives the arm's true reaction on
the airframe, tau_m (about the CoM, in B, weight included) and f_m (force, B), from
MuJoCo's force/torque sensor at the arm's base. The oracle run flies the same scenario
with the CTF off (baseline + L1, the same feedback as CTF+L1) and that truth sent as the
feedforward with the setpoints (the trajectory's feedforward table, ``trajectory.feedforward`` ->
setpoint table -> radio -> dq::Setpoints::torque_ff_B/force_ff_B), evaluated ``lead`` ahead:

    torque_ff(t) = -tau_m(t + lead),   force_ff(t) = -(f_m(t + lead) - m_arm g_B(t + lead))

(m_arm g: the weight of the arm's own moving parts, which the position loop's mass already
holds; the payload's weight is not in it, so the oracle knows the payload). ``lead`` covers
the rotor lag (35 ms) and the path's delays (radio at 100 Hz with 4-6 ms latency, the
controller's sample); :data:`LEADS` are tried in quick runs and the best is the oracle.
Nothing of this can fly: it needs the future of its own truth.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from . import runs as ch6
from .metrics import _stream

WAYPOINT_DT = 0.005   # s: the feedforward table's row spacing (the radio sends at 100 Hz)
LEADS = (0.035, 0.045, 0.055)   # s: candidate leads (rotor lag + path delays)
CUTOFF_HZ = 20.0      # Hz: low-pass of the truth before it is sent
ORACLE_LEAD = 0.045   # s: the lead the report's oracle uses (the best of LEADS on quick runs, docs/ch6.md)


def arm_moving_mass() -> float:
    """Mass of the Delta's moving parts without payload (the plant model's DeltaInertia) [kg]."""
    from deltaquad import DeltaInertia

    m = DeltaInertia(payload_mass=0.0)
    return 3 * m.upper_arm_mass + 3 * m.lower_link_mass + m.platform_mass


def truth_feedforward(first_run_dir: Path, lead: float, lag_inverse: float = 0.0, cutoff_hz: float = CUTOFF_HZ):
    """(t_exp, torque_ff (N,3), force_ff (N,3)) from a first run's truth log, ``lead`` ahead,
    low-passed (zero phase, ``cutoff_hz``: the servo loop's ripple is far above what the
    rotors can follow and would alias through the 100 Hz radio); ``lag_inverse`` [s]: also
    apply (1 + lag_inverse s), the inverse of a first-order lag of that time constant."""
    arm = _stream(Path(first_run_dir), "arm")
    tr = _stream(Path(first_run_dir), "truth")
    t = arm["t"]
    tau = np.column_stack([arm["tau_m_x"], arm["tau_m_y"], arm["tau_m_z"]])
    f = np.column_stack([arm["f_m_x"], arm["f_m_y"], arm["f_m_z"]])
    from deltaquad.rotation import GRAVITY, rotation_from_quat

    R = rotation_from_quat(np.column_stack([tr["qw"], tr["qx"], tr["qy"], tr["qz"]]))
    R = R[np.clip(np.searchsorted(tr["t"], t), 0, len(tr["t"]) - 1)]
    g_B = np.einsum("nji,j->ni", R, np.array([0.0, 0.0, -GRAVITY]))
    f_dyn = f - arm_moving_mass() * g_B
    from .metrics import lowpass

    dt = float(np.median(np.diff(t)))
    tau, f_dyn = lowpass(tau, dt, cutoff_hz), lowpass(f_dyn, dt, cutoff_hz)
    if lag_inverse > 0:
        tau = tau + lag_inverse * np.gradient(tau, dt, axis=0)
        f_dyn = f_dyn + lag_inverse * np.gradient(f_dyn, dt, axis=0)
    tq = np.arange(0.0, t[-1] - lead + 1e-9, WAYPOINT_DT)
    # the settle phase (t_exp < 0) is not logged in experiment time: hold the first value
    tq = np.concatenate([[-ch6.SETTLE], tq])
    ts = np.clip(tq + lead, t[0], t[-1])
    torque_ff = -np.column_stack([np.interp(ts, t, tau[:, k]) for k in range(3)])
    force_ff = -np.column_stack([np.interp(ts, t, f_dyn[:, k]) for k in range(3)])
    return tq, torque_ff, force_ff


def oracle_scenario(run: "ch6.Run", first_run_dir: Path, lead: float = ORACLE_LEAD, quick: bool = False,
                    lag_inverse: float = 0.0, force: bool = False, overrides: tuple = (),
                    cutoff_hz: float = CUTOFF_HZ):
    """The oracle's Scenario: ``run``'s, the CTF off, the truth feedforward as its
    trajectory's feedforward table (``trajectory.feedforward``, docs/scenarios.md; ``force``:
    the true reaction force too, into the position loop; off: measured harmful, as the
    controller's force feedforward, docs/ch6.md)."""
    from deltaquad.trajectory import Feedforward

    s = ch6.scenario(run, quick, overrides)
    tq, tff, fff = truth_feedforward(first_run_dir, lead, lag_inverse, cutoff_hz)
    if not force:
        fff = np.zeros_like(fff)
    traj = dataclasses.replace(s.trajectory, feedforward=Feedforward(tq, tff, fff))
    # baseline + L1; a run with the preview keeps its servo lead (the preview acts on the goal
    # outside the CTF; the CTF's servo feedback and payload estimate are inert with it off)
    ctrl = dataclasses.replace(s.controller, kind="ctf_l1", ctf=False)
    return dataclasses.replace(s, name=f"{s.name}-oracle", controller=ctrl, trajectory=traj)


def fly_oracle(run: "ch6.Run", first_run_dir: Path, out: Path, *, lead: float = ORACLE_LEAD,
               quick: bool = False) -> dict:
    """Fly the oracle of ``run`` from ``first_run_dir``'s truth into ``out``."""
    from deltaquad.sim.runner import run_scenario

    return run_scenario(oracle_scenario(run, first_run_dir, lead, quick), out)
