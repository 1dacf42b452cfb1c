"""The core FlightController behind the simulator's controller port
(``controller.kind = "baseline"``, deltaquad.sim.controller). A Python adapter
over the binding: it works today; the C++ adapter to the same object
(plant/include/dqp/controller_port.hpp) is the simulator's inner-loop version.

Mapping: quat_WB (w, x, y, z) -> roll, pitch, yaw (ZYX, eq. 3.1); omega_B ->
rate; accel_B is the IMU's specific force f_B, so the kinematic acceleration
for the CTF's eq. 3.10 is f_B + R_WB^T g_W. sp_arm is the Delta platform
target in D: the joint command is its inverse kinematics (an unreachable
target is a non-finite setpoint: the controller holds the last one and flags
it). With ``enable_ee_hold`` the same setpoint is read as the planned pose: the
end-effector target in W is x_d,W = s_W + R_z(yaw) (delta_mount_B + p_D), and the
controller's hold (eq. 3.11, full attitude) keeps it against the measured pose
(:func:`ee_hold_factory`). Rotor speeds go to ESC commands through the context's ESC line at the
measured pack voltage.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _core
from .. import delta as _delta
from .params import FlightControllerParams


def _euler(q):
    w, x, y, z = q / np.linalg.norm(q)
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    return np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)),
                     np.arctan2(R[1, 0], R[0, 0])]), R


class CoreFlightControllerAdapter:
    """``acc_feedforward``: the reference acceleration for the position loop, from the
    change of the velocity setpoint between setpoint updates (the port carries position,
    velocity, yaw and arm; the plant sends the slope of its waypoints as the velocity):
    a_W = (v_k - v_{k-1}) / (t_k - t_{k-1}) at each change, held in between; 0 when off."""

    def __init__(self, ctx, params: FlightControllerParams | None = None, acc_feedforward: bool = False):
        from ..sim.controller import INPUT_FIELDS

        p = params or FlightControllerParams()
        p = dataclasses.replace(
            p, quad=ctx.quad, inertia_total=tuple(1.1 * np.asarray(ctx.quad.inertia)),
            position=dataclasses.replace(p.position, mass=ctx.mass, gravity=ctx.gravity),
            l1=dataclasses.replace(p.l1, Ts=ctx.control_dt), att_rate_hz=1.0 / ctx.control_dt,
            enable_ctf=p.enable_ctf and ctx.arm == "delta", enable_ee_hold=p.enable_ee_hold and ctx.arm == "delta")
        self.ctx, self.params = ctx, p
        self.fc = _core.FlightController()
        st = self.fc.init(p.native)
        if st != _core.Status.ok:
            raise ValueError(f"FlightController init failed: {st.name}")
        self._f = {k: slice(o, o + n) for k, (o, n) in INPUT_FIELDS.items()}
        self._g_W = np.array([0.0, 0.0, -ctx.gravity])
        self._mount_B = np.asarray(ctx.quad.delta_mount_B, float)
        self._acc_ff = acc_feedforward
        self._v_prev, self._t_prev, self._a_W = None, 0.0, np.zeros(3)
        self.telemetry = None

    def reset(self):
        self.fc.reset()

    def step(self, inp, out):
        f = self._f
        att, R = _euler(inp[f["quat_WB"]])
        s = _core.Sensors()
        s.pos_W, s.vel_W, s.att, s.rate_B = inp[f["pos_W"]], inp[f["vel_W"]], att, inp[f["omega_B"]]
        s.accel_B = inp[f["accel_B"]] + R.T @ self._g_W
        sp = _core.Setpoints()
        sp.pos_W, sp.vel_W, sp.yaw = inp[f["sp_pos_W"]], inp[f["sp_vel_W"]], float(inp[f["sp_yaw"]][0])
        if self._acc_ff:
            v, t = inp[f["sp_vel_W"]], float(inp[f["t"]][0])
            if self._v_prev is None:
                self._v_prev, self._t_prev = v.copy(), t
            elif np.any(v != self._v_prev):
                self._a_W = (v - self._v_prev) / max(t - self._t_prev, 1e-3)
                self._v_prev, self._t_prev = v.copy(), t
            elif t - self._t_prev > 0.05:  # no change for 50 ms: the reference is not accelerating
                self._a_W = np.zeros(3)
            sp.acc_W = self._a_W
        arm = self.ctx.arm
        if arm == "delta":
            sp.theta = _delta.inverse_kinematics(self.params.ctf.geom, inp[f["sp_arm"]], strict=False)
            if self.params.enable_ee_hold:
                c, sn = np.cos(sp.yaw), np.sin(sp.yaw)
                Rz = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
                # planned end effector; the core's hold limits its correction to
                # EeHoldParams.max_correction around FK(sp.theta), the planned arm pose
                sp.ee_target_W = inp[f["sp_pos_W"]] + Rz @ (self._mount_B + inp[f["sp_arm"]])
        r = self.fc.step(float(inp[f["dt"]][0]), s, sp)
        self.telemetry = r.telemetry
        V = float(inp[f["battery_V"]][0])
        out[0:4] = np.clip([self.ctx.command_for_speed(w, V) for w in np.asarray(r.omega)], 0.0, 1.0)
        if arm == "delta":
            out[4:7] = r.theta_cmd
        elif arm == "serial":
            out[4:7] = inp[f["sp_arm"]]  # joint angles pass through (no serial-arm CTF wired yet)


def factory(ctx) -> CoreFlightControllerAdapter:
    """The core FlightController with its defaults (position loop, CTF, L1 on)."""
    return CoreFlightControllerAdapter(ctx)


def baseline_factory(ctx) -> CoreFlightControllerAdapter:
    """Baseline cascade alone (thesis 4.2): the L1 augmentation off, everything else as
    :func:`factory` (``controller.entry = "deltaquad.control.sim_adapter:baseline_factory"``)."""
    return CoreFlightControllerAdapter(ctx, FlightControllerParams(enable_l1=False))


def l1_factory(ctx) -> CoreFlightControllerAdapter:
    """Baseline + L1 augmentation (thesis 4.3), named explicitly for the step-torque pair."""
    return CoreFlightControllerAdapter(ctx, FlightControllerParams(enable_l1=True))



#: End-effector hold's correction authority when flying a plan [m] (assumed: half the
#: Delta's 80 mm lateral reach; docs/control.md, "Flying a plan").
EE_AUTHORITY = 0.04


def ee_hold_factory(ctx) -> CoreFlightControllerAdapter:
    """Flying a planned pick: position loop, CTF, L1 and the end-effector world hold
    (eq. 3.11) on; the setpoint's arm field is the planned platform position p_D."""
    return CoreFlightControllerAdapter(ctx, FlightControllerParams(enable_ee_hold=True, ee_max_correction=EE_AUTHORITY),
                                       acc_feedforward=True)


def tracking_factory(ctx) -> CoreFlightControllerAdapter:
    """As :func:`factory` (direct joint commands from the setpoint's p_D) with the
    reference-acceleration feedforward: flying a planned trajectory without the hold."""
    return CoreFlightControllerAdapter(ctx, acc_feedforward=True)
