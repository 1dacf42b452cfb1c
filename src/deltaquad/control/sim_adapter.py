"""The core FlightController behind the simulator's controller port
(deltaquad.sim.controller): the parameters a simulated vehicle's controller
runs with (:func:`sim_params`), and the Python adapter over the binding
(``controller.impl = "python"``), kept to cross-check the C++ port
(plant/include/dqp/flight_controller_port.hpp, the default) step for step.

Mapping (the same in the C++ port): quat_WB (w, x, y, z) -> roll, pitch, yaw
(ZYX, eq. 3.1); omega_B -> rate; accel_B is the IMU's specific force f_B, so
the kinematic acceleration for the CTF's eq. 3.10 is f_B + R_WB^T g_W. sp_arm
is the Delta platform target in D: the joint command is its inverse
kinematics (an unreachable target is a non-finite setpoint: the controller
holds the last one and flags it); for the serial arm sp_arm is the joint
angles. With the end-effector hold on, its world target is the platform
setpoint seen from the position setpoint, level at the yaw setpoint:
ee_target_W = sp_pos_W + R_z(sp_yaw) (mount_B + sp_arm); flying a plan
(:func:`ee_hold_factory`), the core limits the hold's correction to
EeHoldParams.max_correction around FK(sp.theta), the planned arm pose
(``controller.ee_max_correction``). sp_acc_W, the reference acceleration the
waypoints carry, is the position loop's feedforward sp.acc_W (as in the C++ port);
``acc_feedforward`` adds an estimate for setpoint streams that carry none. Rotor
speeds go to ESC commands through the context's ESC line at the measured pack voltage.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .. import _core
from .. import delta as _delta
from ..sim.port import INPUT_FIELDS
from .params import FlightControllerParams


def _euler(q):
    w, x, y, z = q / np.linalg.norm(q)
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    return np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)),
                     np.arctan2(R[1, 0], R[0, 0])]), R


def sim_params(ctx, params: FlightControllerParams | None = None, *, enable_ctf: bool = True,
               enable_l1: bool = True, enable_position: bool = True, enable_ee_hold: bool = False,
               ctf_model: str = "full", ee_max_correction: float | None = None, enable_preview: bool = False,
               enable_servo_feedback: bool = False, enable_payload_estimate: bool = False,
               enable_force_ff: bool = False) -> FlightControllerParams:
    """The controller's parameters for the simulated vehicle of ``ctx`` (ControllerContext):
    its airframe, the mass it knows (payload excluded), total inertia +10 % for the arm, the
    L1 designed for the control period, and the switches. Serial arm: the CTF uses the
    serial-arm model (serial_arm_reaction), the Delta's inertia cancellation and end-effector
    hold are off, the joint command limits are the serial joints' (+-pi). ``ee_max_correction``
    [m]: EeHoldParams.max_correction (None: the one of ``params``; the scenario's
    ``controller.ee_max_correction``)."""
    p = params or FlightControllerParams()
    if ee_max_correction is not None:
        p = dataclasses.replace(p, ee_max_correction=float(ee_max_correction))
    arm = ctx.arm
    ctf = dataclasses.replace(p.ctf, model=ctf_model)
    ee_geom = p.ee_geom
    if arm == "serial":
        ctf = dataclasses.replace(ctf, inertia_cancellation=False)
        ee_geom = dataclasses.replace(ee_geom, theta_min=-math.pi, theta_max=math.pi)
        enable_ee_hold = False
    if arm == "none":
        enable_ctf = enable_ee_hold = False
    if getattr(ctx, "servo_ideal", False):
        # the thesis' assumption: the joints follow the goal; the CTF's servo model is the ideal
        # loop (sim.servo.IDEAL_OMEGA, critically damped) and the goal is sent every attitude step
        from ..sim.servo import IDEAL_OMEGA

        ideal = dataclasses.replace(ctf.servo, omega_n=IDEAL_OMEGA, zeta=1.0, acc_max=1e4)
        ctf = dataclasses.replace(ctf, servo=ideal)
        p = dataclasses.replace(p, servo_rate_hz=1.0 / ctx.control_dt,
                                arm_ff=dataclasses.replace(p.arm_ff, servo_lead=2.0 / IDEAL_OMEGA, servo=ideal))
    return dataclasses.replace(
        p, quad=ctx.quad, inertia_total=tuple(1.1 * np.asarray(ctx.quad.inertia)),
        position=dataclasses.replace(p.position, mass=ctx.mass, gravity=ctx.gravity),
        l1=dataclasses.replace(p.l1, Ts=ctx.control_dt), att_rate_hz=1.0 / ctx.control_dt, ctf=ctf,
        ee_geom=ee_geom, enable_ctf=enable_ctf, enable_l1=enable_l1, enable_position=enable_position,
        enable_ee_hold=enable_ee_hold, enable_preview=enable_preview, enable_servo_feedback=enable_servo_feedback,
        enable_payload_estimate=enable_payload_estimate, enable_force_ff=enable_force_ff)


def ee_target_W(sp_pos_W, sp_yaw: float, mount_B, sp_arm) -> np.ndarray:
    """ee_target_W = sp_pos_W + R_z(sp_yaw) (mount_B + sp_arm) [m]."""
    c, s = math.cos(sp_yaw), math.sin(sp_yaw)
    v = np.asarray(mount_B, float) + np.asarray(sp_arm, float)
    return np.asarray(sp_pos_W, float) + np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


class CoreFlightControllerAdapter:
    """The reference acceleration sp.acc_W is the input's sp_acc_W (the waypoints'
    ``acceleration``, 0 where they give none), as in the C++ port. ``acc_feedforward``
    (for scenarios whose waypoints carry no acceleration, e.g. planned trajectories
    written before the field existed): while every sp_acc_W received so far is zero, the
    reference acceleration is estimated from the change of the velocity setpoint between
    setpoint updates (the plant sends the slope of its waypoints as the velocity):
    a_W = (v_k - v_{k-1}) / (t_k - t_{k-1}) at each change, held in between; zero after
    50 ms without a change. From the first non-zero sp_acc_W on, the input is used alone
    (the waypoints give the acceleration). Off (default): the input alone, always."""

    def __init__(self, ctx, params: FlightControllerParams | None = None, serial=None,
                 acc_feedforward: bool = False):
        """``params``: as made by :func:`sim_params` (default: sim_params(ctx)); ``serial``:
        the controller's SerialArm model for the CTF (arm = 'serial')."""

        p = params if params is not None else sim_params(ctx)
        self.ctx, self.params = ctx, p
        self.fc = _core.FlightController()
        st = self.fc.init(p.native)
        if st != _core.Status.ok:
            raise ValueError(f"FlightController init failed: {st.name}")
        if ctx.arm == "serial" and serial is not None and p.enable_ctf:
            self._serial_model = _core.SerialArmReactionModel(serial.native, np.asarray(ctx.quad.delta_mount_B))
            self.fc.set_serial_arm_model(self._serial_model)
        self._f = {k: slice(o, o + n) for k, (o, n) in INPUT_FIELDS.items()}
        self._g_W = np.array([0.0, 0.0, -ctx.gravity])
        self.telemetry = None
        self._volt = float(ctx.v_nominal)
        self._acc_ff = acc_feedforward
        self._v_prev, self._t_prev, self._a_W = None, 0.0, np.zeros(3)
        self._acc_given = False

    def reset(self):
        self.fc.reset()
        self._volt = float(self.ctx.v_nominal)
        self.telemetry = None
        self._v_prev, self._t_prev, self._a_W = None, 0.0, np.zeros(3)
        self._acc_given = False

    def telemetry_row(self, row) -> bool:
        """The telemetry stream's row (deltaquad._plant.TELEMETRY_COLUMNS), as the C++ port fills it."""
        t = self.telemetry
        if t is None:
            return False
        row[0:3], row[3:6], row[6:9], row[9:12] = (t.torque_baseline_B, t.torque_ff_B, t.torque_l1_B,
                                                   t.torque_cmd_B)
        row[12] = t.thrust_cmd
        row[13:16] = t.att_cmd
        row[16] = float(t.flags)
        row[17], row[18] = t.l1[0].sigma_m, t.l1[1].sigma_m
        row[19:22] = t.ctf.torque_arm_B
        row[22:25] = self._att
        return True

    def step(self, inp, out):
        f = self._f
        att, R = _euler(inp[f["quat_WB"]])
        self._att = att
        s = _core.Sensors()
        s.pos_W, s.vel_W, s.att, s.rate_B = inp[f["pos_W"]], inp[f["vel_W"]], att, inp[f["omega_B"]]
        s.accel_B = inp[f["accel_B"]] + R.T @ self._g_W
        if self.ctx.arm != "none":
            s.theta_meas = inp[f["arm_angle"]]
        sp = _core.Setpoints()
        sp.torque_ff_B, sp.force_ff_B = inp[f["sp_torque_ff_B"]], inp[f["sp_force_ff_B"]]
        ahead = inp[f["sp_arm_ahead"]]
        sp.pos_W, sp.vel_W, sp.yaw = inp[f["sp_pos_W"]], inp[f["sp_vel_W"]], float(inp[f["sp_yaw"]][0])
        a_in = inp[f["sp_acc_W"]]
        sp.acc_W = a_in
        if self._acc_ff and not self._acc_given and np.any(a_in != 0):
            self._acc_given = True  # the waypoints carry the acceleration: no estimate from here on
        if self._acc_ff and not self._acc_given:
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
            if np.isfinite(ahead).all():
                th = _delta.inverse_kinematics(self.params.ctf.geom, ahead, strict=False)
                if np.isfinite(th).all():
                    sp.theta_ahead = th
            if self.params.enable_ee_hold:
                sp.ee_target_W = ee_target_W(inp[f["sp_pos_W"]], sp.yaw, self.ctx.quad.delta_mount_B,
                                             inp[f["sp_arm"]])
        elif arm == "serial":
            sp.theta = inp[f["sp_arm"]]
            sp.theta_ahead = ahead
        r = self.fc.step(float(inp[f["dt"]][0]), s, sp)
        self.telemetry = r.telemetry
        V = float(inp[f["battery_V"]][0])
        if math.isfinite(V):  # a bad reading: the last finite one
            self._volt = V
        u = np.clip([self.ctx.command_for_speed(w, self._volt) for w in np.asarray(r.omega)], 0.0, 1.0)
        out[0:4] = np.where(np.isfinite(u), u, 0.0)
        out[4:7] = r.theta_cmd if arm != "none" else 0.0


def factory(ctx) -> CoreFlightControllerAdapter:
    return CoreFlightControllerAdapter(ctx)


#: End-effector hold's correction authority when flying a plan [m] (assumed: half the
#: Delta's 80 mm lateral reach; docs/control.md, "Flying a plan").
EE_AUTHORITY = 0.04


def ee_hold_factory(ctx) -> CoreFlightControllerAdapter:
    """Flying a planned pick: position loop with the reference acceleration, CTF, L1 and
    the end-effector world hold (eq. 3.11, correction authority EE_AUTHORITY); the
    setpoint's arm field is the planned platform position p_D."""
    p = sim_params(ctx, FlightControllerParams(ee_max_correction=EE_AUTHORITY), enable_ee_hold=True)
    return CoreFlightControllerAdapter(ctx, p, acc_feedforward=True)


def tracking_factory(ctx) -> CoreFlightControllerAdapter:
    """As :func:`factory` (direct joint commands from the setpoint's p_D) with the
    reference-acceleration feedforward: flying a planned trajectory without the hold."""
    return CoreFlightControllerAdapter(ctx, acc_feedforward=True)
