"""Identification of the CTF's servo model (core/servo_model.hpp) from the simulator's
RX-24F model (plant/include/dqp/servo.hpp), as one would identify a real servo on a bench.

The test bench is ``deltaquad._plant.servo_run``: the plant's servo law (compliance loop,
DC-motor torque-speed line, 0.29 deg quantisation, goals held at the bus rate) driving a
pure inertia, the Delta's upper arm with its reflected rotor inertia and its share of the
lower links and platform (:func:`joint_inertia`). Step responses of several sizes are
recorded; the core model (second order, omega_n and zeta, driven by the same held goals
at the attitude rate) is fitted to them by least squares. Then the servo's lag on a
minimum-jerk move like the Chapter-6 one is measured (the time shift that best aligns the
joint with its goal): that is the preview's ``servo_lead``.

Nothing here runs in flight: the identified figures are the core's defaults
(``reference_flight_controller_params``, ``control.params``), and
``tests/python/test_servo_identification.py`` re-identifies and checks that they agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BENCH_DT = 1e-3     # s: the plant's physics step
CTRL_DT = 2e-3      # s: the controller's step (the core model integrates at it)
VOLTAGE = 11.7      # V: a 3S pack in mid-discharge (the Chapter-6 runs: 11.4-12.4 V)
STEPS_DEG = (2.0, 5.0, 10.0, 20.0)
STEP_T = 0.4        # s per step response


def joint_inertia() -> float:
    """The inertia the servo drives [kg m^2]: reflected rotor (ServoParams.armature) + the
    upper arm about its hinge + a third of the platform (one of three arms carries it) and
    half of the lower link (its upper end rides the elbow), at the upper arm's length."""
    from .. import DeltaGeometry, DeltaInertia
    from ..sim.servo import ServoParams

    g, m = DeltaGeometry(), DeltaInertia(payload_mass=0.0)
    return (ServoParams().armature + m.upper_arm_inertia
            + (m.lower_link_mass / 2 + m.platform_mass / 3) * g.upper_arm ** 2)


def bench(goal: np.ndarray, theta0: float = 0.0, *, inertia: float | None = None) -> np.ndarray:
    """The plant's servo on the bench: joint angle [rad] at BENCH_DT for the goal samples
    (held at the bus rate by the bench itself)."""
    from .. import _plant
    from ..sim.servo import ServoParams

    J = joint_inertia() if inertia is None else inertia
    th, _, _, _ = _plant.servo_run(ServoParams().native(), np.asarray(goal, float), VOLTAGE, BENCH_DT, J, 0.0,
                                   theta0)
    return np.asarray(th)


def core_model(goal_ctrl: np.ndarray, omega_n: float, zeta: float) -> np.ndarray:
    """The core's servo model (dq::servo_update) at CTRL_DT on the controller's goal samples."""
    from .. import _core

    p = _core.ServoParams()
    p.omega_n, p.zeta, p.rate_max, p.acc_max = omega_n, zeta, 13.2, 1e4
    s = _core.ServoState()
    s.theta = np.array([goal_ctrl[0], 0.0, 0.0])
    out = np.empty(len(goal_ctrl))
    for k, g in enumerate(goal_ctrl):
        out[k] = _core.servo_update(p, s, np.array([g, 0.0, 0.0]), CTRL_DT).theta[0]
    return out


@dataclass(frozen=True)
class ServoIdentification:
    omega_n: float      # rad/s
    zeta: float         # -
    rms_error: float    # rad, fit residual over all steps
    servo_lag: float    # s, on the minimum-jerk move
    steps: tuple        # (step size [rad], bench response, model response) per step, at CTRL_DT


def _bus_held(goal_fine: np.ndarray, bus_hz: float = 100.0) -> np.ndarray:
    every = int(round(1.0 / (bus_hz * BENCH_DT)))
    idx = (np.arange(len(goal_fine)) // every) * every
    return goal_fine[idx]


def identify() -> ServoIdentification:
    """Fit (omega_n, zeta) to the bench's step responses; measure the lag on a move."""
    from scipy.optimize import least_squares

    n = int(round(STEP_T / BENCH_DT))
    step_at = 0.01
    data = []
    for a_deg in STEPS_DEG:
        a = math.radians(a_deg)
        t = np.arange(n) * BENCH_DT
        goal = np.where(t >= step_at, a, 0.0)
        th = bench(goal)
        # the controller's view: every second bench sample, goals held at the bus rate
        data.append((a, th[::2], _bus_held(goal)[::2]))

    def resid(x):
        r = [(core_model(g, x[0], x[1]) - th) / a for a, th, g in data]
        return np.concatenate(r)

    fit = least_squares(resid, x0=[40.0, 0.8], bounds=([5.0, 0.1], [400.0, 3.0]))
    wn, z = (float(v) for v in fit.x)
    rms = float(np.sqrt(np.mean(np.concatenate([(core_model(g, wn, z) - th) for a, th, g in data]) ** 2)))
    steps = tuple((a, th, core_model(g, wn, z)) for a, th, g in data)
    return ServoIdentification(wn, z, rms, move_lag(), steps)


def move_lag(amplitude_deg: float = 15.0, T: float = 0.5) -> float:
    """The servo's lag [s] on a minimum-jerk move of ``amplitude_deg`` over ``T`` (the
    Chapter-6 base move turns the joints by 5-17 deg in 0.5 s): the shift d minimising
    |theta(t) - goal(t - d)| (goal = the smooth move, sampled at the bus rate as flown)."""
    t = np.arange(int(round((T + 0.5) / BENCH_DT))) * BENCH_DT
    s = np.clip((t - 0.1) / T, 0.0, 1.0)
    ref = math.radians(amplitude_deg) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    th = bench(_bus_held(ref))
    shifts = np.arange(0, 61) * BENCH_DT
    err = [np.sqrt(np.mean((th - np.interp(t - d, t, ref)) ** 2)) for d in shifts]
    return float(shifts[int(np.argmin(err))])


if __name__ == "__main__":
    r = identify()
    print(f"omega_n = {r.omega_n:.1f} rad/s, zeta = {r.zeta:.3f}, fit rms {math.degrees(r.rms_error):.3f} deg, "
          f"lag on the move {r.servo_lag * 1e3:.0f} ms (joint inertia {joint_inertia():.3e} kg m^2)")
