"""A Python reference of the C++ controller port (plant/include/dqp/flight_controller_port.hpp)
for the tests ONLY: the core FlightController through its binding, with the port's
mapping re-derived independently (attitude from scipy's Rotation, the end-effector target
and the ESC command written out), so that a test can hold the port to it step for step.

Mapping: quat_WB (w, x, y, z) -> roll, pitch, yaw (ZYX, eq. 3.1); omega_B -> rate;
accel_B is the IMU's specific force f_B, so the kinematic acceleration for the CTF's
eq. 3.10 is f_B + R_WB^T g_W. sp_arm is the Delta platform target in D: the joint command
is its inverse kinematics (unreachable: a non-finite setpoint, the controller holds the
last one and flags it); for the serial arm sp_arm is the joint angles. With the
end-effector hold on, its world target is ee_target_W = sp_pos_W + R_z(sp_yaw) (mount_B +
sp_arm). sp_acc_W is the position loop's feedforward sp.acc_W. Rotor speeds go to ESC commands
u = omega / (omega_max V / V_nominal) at the measured pack voltage, clipped to [0, 1].
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from deltaquad import _core
from deltaquad import delta as _delta
from deltaquad.control.params import FlightControllerParams
from deltaquad.sim.controller import sim_params
from deltaquad.sim.port import INPUT_FIELDS


def _euler(q):
    r = Rotation.from_quat(np.asarray(q, float), scalar_first=True)
    return r.as_euler("ZYX")[::-1].copy(), r.as_matrix()


def ee_target_W(sp_pos_W, sp_yaw: float, mount_B, sp_arm) -> np.ndarray:
    """ee_target_W = sp_pos_W + R_z(sp_yaw) (mount_B + sp_arm) [m]."""
    c, s = math.cos(sp_yaw), math.sin(sp_yaw)
    v = np.asarray(mount_B, float) + np.asarray(sp_arm, float)
    return np.asarray(sp_pos_W, float) + np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


class ReferenceFlightController:
    """The port's mapping around the core FlightController (binding); ``step(inp, out)`` and
    ``telemetry_row(row)`` as the plant calls them."""

    def __init__(self, ctx, params: FlightControllerParams | None = None, serial=None):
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
        self._f = {k: slice(o, o + n) for k, (o, n) in INPUT_FIELDS.items()}  # by name, from the binding
        self._g_W = np.array([0.0, 0.0, -ctx.gravity])
        self.telemetry = None
        self._volt = float(ctx.v_nominal)

    def reset(self):
        self.fc.reset()
        self._volt = float(self.ctx.v_nominal)
        self.telemetry = None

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
        row[25] = t.payload.mass
        row[26:29] = t.force_ff_B
        return True

    def step(self, inp, out):
        f = self._f
        att, R = _euler(inp[f["quat_WB"]])
        self._att = att
        s = _core.Sensors()
        s.pos_W, s.vel_W, s.att, s.rate_B = inp[f["pos_W"]], inp[f["vel_W"]], att, inp[f["omega_B"]]
        s.accel_B = inp[f["accel_B"]] + R.T @ self._g_W
        sp = _core.Setpoints()
        sp.pos_W, sp.vel_W, sp.yaw = inp[f["sp_pos_W"]], inp[f["sp_vel_W"]], float(inp[f["sp_yaw"]][0])
        sp.acc_W = inp[f["sp_acc_W"]]
        sp.torque_ff_B, sp.force_ff_B = inp[f["sp_torque_ff_B"]], inp[f["sp_force_ff_B"]]
        arm = self.ctx.arm
        if arm != "none":
            s.theta_meas = inp[f["arm_angle"]]
            if arm == "delta":
                s.tau_load = inp[f["arm_load"]]
        ahead = inp[f["sp_arm_ahead"]]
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
        u = np.clip(np.asarray(r.omega) / (self.ctx.quad.omega_max * max(self._volt, 1.0) / self.ctx.v_nominal),
                    0.0, 1.0)
        out[0:4] = np.where(np.isfinite(u), u, 0.0)
        out[4:7] = r.theta_cmd if arm != "none" else 0.0


def reference_for(spec, ctx) -> ReferenceFlightController:
    """The reference with the parameters the C++ port flies for scenario controller ``spec``."""
    params = sim_params(ctx, ctf_model=spec.ctf_model, ee_max_correction=spec.ee_max_correction, **spec.switches())
    return ReferenceFlightController(ctx, params, serial=ctx.serial)
