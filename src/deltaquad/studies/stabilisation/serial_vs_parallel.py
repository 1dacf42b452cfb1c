"""Thesis 6.1.4: parallel (Delta) versus serial arm, and how the ratio depends on the
comparison (the 6.7/sensitivity rows of metrics.json; docs/ch6.md).

Both arms follow the SAME platform / tool path in D (the base move of thesis 6.1.1 on a
minimum-jerk profile of duration T), carry the same 25 g payload and use the same three
RX-24F servos (DeltaInertia().actuator_mass). Reaction torques come from the core's
validated models: ``deltaquad.delta.base_reaction`` (Newton-Euler of every body) and
``deltaquad.serial`` (recursive Newton-Euler), about the vehicle's centre of mass in B.

Torque definitions (rows carry which):
* ``total``: the whole reaction torque (weight included) - what the airframe feels.
* ``dynamic``: total minus the static torque at the same configuration (v = a = 0).
* ``actuator``: the thesis' eq. 3.9 reading, only the reaction of the base-mounted
  actuators' torques (Delta: -sum tau_i u_i, model "thesis"; serial: minus the torques of
  the joints on the base, the yaw and shoulder servos).

Peak pitch error ratios come from a linear model of the baseline attitude loop (angle PID
-> rate PI -> first-order motor lag -> J w' = u + d, the gains of
``deltaquad.control.params``, J = inertia_total) driven by the change of the reaction
torque about the excited axis (body x, our roll): the same loop for both arms, so the
ratio isolates the arm. It is a model, not a flight; the flown pair is 6.7/parallel and
6.7/serial.
"""

from __future__ import annotations

import math

import numpy as np

from . import runs

DT = 1e-3


def _path(T: float, dt: float = DT):
    t = np.arange(0.0, T + 1.5, dt) - 0.25
    p, v, a = runs.min_jerk(runs.MOVE_START, runs.MOVE_END, T, t)
    return t, p, v, a


def delta_reaction(T: float, definition: str, payload: float = 0.025):
    """Body-frame reaction torque (N,3) [N m] of the Delta along the move of duration T."""
    from deltaquad import DeltaGeometry, DeltaInertia, QuadParams, delta

    g, m = DeltaGeometry(), DeltaInertia(payload_mass=payload)
    t, p, v, a = _path(T)
    mount = QuadParams().delta_mount_B
    model = "thesis" if definition == "actuator" else "full"
    r = delta.base_reaction(g, m, p, v, a, model=model, mount_offset_B=mount)
    tau = r.torque_B
    if definition == "dynamic":
        tau = tau - delta.base_reaction(g, m, p, 0 * v, 0 * a, mount_offset_B=mount).torque_B
    return t, tau


def serial_design(name: str):
    """(SerialArm, elbow branch) of a named serial design."""
    from deltaquad import DeltaInertia, SerialArm
    from deltaquad.inertia import serial_links

    d = DeltaInertia(payload_mass=0.025)
    links = {"compact": (0.03, 0.13, 0.13), "short": (0.03, 0.10, 0.10), "long": (0.03, 0.20, 0.20),
             "long_low": (0.03, 0.26, 0.26)}
    base, _, rest = name.partition("+")
    drop, l2, l3 = links[base]
    mass, com, inertia = serial_links(d, drop, l2, l3)
    if "elbow_at_base" in rest:
        # elbow servo moved onto link 1 (drives the elbow through a belt/rod; its mass at the shoulder)
        ms = d.actuator_mass
        m2_tube = mass[1] - ms
        x2 = l2 / 2
        mass = (mass[0] + ms, m2_tube, mass[2])
        com = (((mass[0] - ms) * com[0][2] + ms * (-drop)) / mass[0],), com[1], com[2]
        com = ((0.0, 0.0, com[0][0]), (x2, 0.0, 0.0), com[2])
        rod = m2_tube * l2**2 / 12
        inertia = (inertia[0], (1e-6, rod, rod), inertia[2])
    arm = SerialArm(shoulder_drop=drop, upper_link=l2, fore_link=l3, link_mass=mass, link_com=com,
                    link_inertia=inertia, payload_mass=d.payload_mass)
    branch = "down" if "elbow_down" in rest else "up"
    return arm, branch


def serial_reaction(name: str, T: float, definition: str):
    """Body-frame reaction torque (N,3) [N m] of a serial design along the same path."""
    from deltaquad import QuadParams, serial

    arm, branch = serial_design(name)
    t, p, v, a = _path(T)
    q, qd, qdd = serial.joint_motion(arm, p, v, a, yaw_hint=math.pi / 2)
    if branch == "down":
        # the other elbow branch: mirror about the shoulder-tool line (q2' = 2 phi - q2, q3' = -q3)
        r = np.hypot(p[:, 0], p[:, 1])
        phi = np.arctan2(-p[:, 2] - arm.shoulder_drop, r)
        q = np.column_stack([q[:, 0], 2 * phi - q[:, 1], -q[:, 2]])
        q[:, 0] = np.unwrap(q[:, 0])
        qd = np.gradient(q, DT, axis=0)
        qdd = np.gradient(qd, DT, axis=0)
        assert np.allclose(serial.forward_kinematics(arm, q), p, atol=1e-9)
    mount = np.asarray(QuadParams().delta_mount_B)
    tau_j, f, tq = serial.inverse_dynamics(arm, q, qd, qdd)
    if definition == "dynamic":
        _, f0, tq0 = serial.inverse_dynamics(arm, q, 0 * qd, 0 * qdd)
        f, tq = f - f0, tq - tq0
    if definition == "actuator":
        # reaction of the base-mounted servos only: yaw about z_D, shoulder about link 1's y axis
        y1 = np.column_stack([-np.sin(q[:, 0]), np.cos(q[:, 0]), np.zeros(len(q))])
        tq = -(tau_j[:, [0]] * np.array([0.0, 0.0, 1.0]) + tau_j[:, [1]] * y1)
        f = np.zeros_like(tq)
    tau_B = tq + np.cross(mount, f)
    return t, tau_B


def attitude_response(t: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Roll angle [rad] of the linear baseline loop under body-x disturbance torque d(t) [N m]."""
    from scipy.signal import StateSpace, lsim

    from deltaquad.control.params import FlightControllerParams

    p = FlightControllerParams()
    a, r = p.attitude.roll.angle, p.attitude.roll.rate
    J = p.inertia_total[0]
    tau = p.quad.motor_tau
    # x = [phi, w, Ia, Ir, u]; e = -phi; w_cmd = kp e + ki Ia - kd w; u_cmd = kpr (w_cmd - w) + kir Ir
    A = np.zeros((5, 5))
    A[0, 1] = 1.0
    A[1, 4] = 1.0 / J
    A[2, 0] = -1.0
    wc = np.array([-a.kp, -a.kd, a.ki, 0.0, 0.0])
    A[3] = wc - np.array([0.0, 1.0, 0.0, 0.0, 0.0])
    ucmd = r.kp * (wc - np.array([0.0, 1.0, 0.0, 0.0, 0.0])) + r.ki * np.array([0.0, 0.0, 0.0, 1.0, 0.0])
    A[4] = ucmd / tau
    A[4, 4] -= 1.0 / tau
    B = np.array([[0.0], [1.0 / J], [0.0], [0.0], [0.0]])
    C = np.array([[1.0, 0.0, 0.0, 0.0, 0.0]])
    _, y, _ = lsim(StateSpace(A, B, C, np.zeros((1, 1))), d, t - t[0])
    return np.asarray(y)


DESIGNS = ("compact", "compact+elbow_at_base", "compact+elbow_down", "short", "long", "long_low",
           "long_low+elbow_down")
DURATIONS = (0.25, 0.5, 1.0)
# (parallel definition, serial definition): "mixed" compares the Delta's dynamic part with the
# serial arm's total torque, the mismatch that reproduces the thesis' ratio (docs/ch6.md)
DEFINITIONS = {"total": ("total", "total"), "dynamic": ("dynamic", "dynamic"),
               "actuator": ("actuator", "actuator"), "mixed": ("dynamic", "total")}


def _peaks(t, tau):
    from .metrics import torque_rate

    x = tau[:, :2]
    change = x - x[0]
    rate = np.linalg.norm(torque_rate(x, DT), axis=1)
    err = np.abs(attitude_response(t, change[:, 0]))
    return {"abs": float(np.linalg.norm(x, axis=1).max()), "change": float(np.linalg.norm(change, axis=1).max()),
            "rate": float(rate.max()), "pitch": float(err.max())}


def sensitivity() -> list[dict]:
    """One row per (serial design, move duration, torque definition): serial/parallel ratios.

    ratio_peak_torque_change: peak |change of tau_m (x, y)| from its value before the move
    (what thesis fig. 6.7 reads: "changes from 0 to -5 / -30 mNm"), with the row's definition;
    ratio_peak_total_torque / ratio_peak_dynamic_torque: peak |tau_m (x, y)| with the total /
    dynamic definition for both arms (independent of the row's definition); rate and pitch
    error from the row's definition."""
    par, ser = {}, {}

    def P(T, d):
        if (T, d) not in par:
            par[T, d] = _peaks(*delta_reaction(T, d))
        return par[T, d]

    def S(name, T, d):
        if (name, T, d) not in ser:
            ser[name, T, d] = _peaks(*serial_reaction(name, T, d))
        return ser[name, T, d]

    rows = []
    for T in DURATIONS:
        for defn, (dp, ds) in DEFINITIONS.items():
            for name in DESIGNS:
                p, s = P(T, dp), S(name, T, ds)
                rows.append({
                    "design": name, "move_duration_s": T, "torque_definition": defn,
                    "parallel_change_mNm": 1e3 * p["change"], "serial_change_mNm": 1e3 * s["change"],
                    "ratio_peak_torque_change": s["change"] / p["change"],
                    "ratio_peak_total_torque": S(name, T, "total")["abs"] / P(T, "total")["abs"],
                    "ratio_peak_dynamic_torque": S(name, T, "dynamic")["abs"] / P(T, "dynamic")["abs"],
                    "ratio_peak_torque_rate": s["rate"] / p["rate"],
                    "ratio_peak_pitch_error": s["pitch"] / p["pitch"],
                })
    return rows


def fair_pair(T: float = runs.MOVE_DURATION) -> dict:
    """The default comparison (compact serial, elbow servo on the arm, total torque)."""
    t, tp = delta_reaction(T, "total")
    _, ts = serial_reaction("compact", T, "total")
    return {"t": t, "parallel_mNm": 1e3 * tp, "serial_mNm": 1e3 * ts}


__all__ = ["sensitivity", "fair_pair", "delta_reaction", "serial_reaction", "attitude_response", "serial_design",
           "DESIGNS", "DURATIONS", "DEFINITIONS"]
