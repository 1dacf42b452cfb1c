"""A minimal hover controller for the simulator's tests ONLY (the flight controller is
core/'s FlightController). Position PID -> thrust vector -> attitude PD on the
quaternion error -> torques -> inverse of the X mixer (rotor layout of
core/include/dq/quadrotor.hpp) -> rotor speeds -> ESC commands at the measured voltage.
Plain-float math so that it costs little per call."""

from __future__ import annotations

import math

import numpy as np

from deltaquad.sim.port import INPUT_FIELDS

_F = {k: o for k, (o, _) in INPUT_FIELDS.items()}  # field offsets in the input array
assert _F["vel_W"] == _F["pos_W"] + 3


class HoverController:
    def __init__(self, ctx, wn_pos=2.5, zeta_pos=1.0, ki_pos=1.0, wn_att=14.0, zeta_att=0.8):
        q = ctx.quad
        self.ctx = ctx
        self.m = ctx.mass
        self.g = ctx.gravity
        self.dt = ctx.control_dt
        self.I = tuple(q.inertia)
        self.kp, self.kd, self.ki = wn_pos**2, 2 * zeta_pos * wn_pos, ki_pos
        self.kq, self.kw = wn_att**2, 2 * zeta_att * wn_att
        P = q.rotor_positions()
        s = q.rotor_spins()
        A = np.vstack([np.ones(4), P[:, 1], -P[:, 0], -s * q.k_Q / q.k_F])
        self.Ainv = [list(map(float, r)) for r in np.linalg.inv(A)]
        self.kF = q.k_F
        self.wmax, self.vnom = q.omega_max, ctx.v_nominal
        self.reset()

    def reset(self):
        self.ix = self.iy = self.iz = 0.0

    def factory(ctx):  # noqa: N805  (used as module:factory)
        return HoverController(ctx)

    def step(self, inp, out):
        v = inp.tolist()
        px, py, pz, vx, vy, vz = v[_F["pos_W"]:_F["pos_W"] + 6]  # pos_W, vel_W
        qw, qx, qy, qz = v[_F["quat_WB"]:_F["quat_WB"] + 4]
        wx, wy, wz = v[_F["omega_B"]:_F["omega_B"] + 3]
        sx, sy, sz = v[_F["sp_pos_W"]:_F["sp_pos_W"] + 3]
        svx, svy, svz = v[_F["sp_vel_W"]:_F["sp_vel_W"] + 3]
        yaw = v[_F["sp_yaw"]]
        V = v[_F["battery_V"]]
        ex, ey, ez = sx - px, sy - py, sz - pz
        dt = self.dt
        self.ix = max(-2.0, min(2.0, self.ix + ex * dt))
        self.iy = max(-2.0, min(2.0, self.iy + ey * dt))
        self.iz = max(-2.0, min(2.0, self.iz + ez * dt))
        ax = self.kp * ex + self.kd * (svx - vx) + self.ki * self.ix
        ay = self.kp * ey + self.kd * (svy - vy) + self.ki * self.iy
        az = self.kp * ez + self.kd * (svz - vz) + self.ki * self.iz + self.g
        # desired body z and attitude (yaw-first construction)
        n = math.sqrt(ax * ax + ay * ay + az * az)
        b3 = (ax / n, ay / n, az / n)
        c = (math.cos(yaw), math.sin(yaw), 0.0)
        b2 = (b3[1] * c[2] - b3[2] * c[1], b3[2] * c[0] - b3[0] * c[2], b3[0] * c[1] - b3[1] * c[0])
        nb2 = math.sqrt(sum(x * x for x in b2))
        b2 = tuple(x / nb2 for x in b2)
        b1 = (b2[1] * b3[2] - b2[2] * b3[1], b2[2] * b3[0] - b2[0] * b3[2], b2[0] * b3[1] - b2[1] * b3[0])
        # rotation matrices: R (current) from q, Rd columns b1 b2 b3
        R = ((1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)),
             (2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)),
             (2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)))
        Rd = ((b1[0], b2[0], b3[0]), (b1[1], b2[1], b3[1]), (b1[2], b2[2], b3[2]))
        # E = Rd^T R - R^T Rd, e_R = vee(E) / 2
        M = [[sum(Rd[k][i] * R[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
        erx = 0.5 * (M[2][1] - M[1][2])
        ery = 0.5 * (M[0][2] - M[2][0])
        erz = 0.5 * (M[1][0] - M[0][1])
        T = self.m * (ax * R[0][2] + ay * R[1][2] + az * R[2][2])
        tx = self.I[0] * (-self.kq * erx - self.kw * wx)
        ty = self.I[1] * (-self.kq * ery - self.kw * wy)
        tz = self.I[2] * (-0.3 * self.kq * erz - 0.5 * self.kw * wz)
        wscale = self.wmax * max(V, 1.0) / self.vnom
        for i in range(4):
            a = self.Ainv[i]
            f = a[0] * T + a[1] * tx + a[2] * ty + a[3] * tz
            w = math.sqrt(max(f, 0.0) / self.kF)
            out[i] = w / wscale


def factory(ctx):
    return HoverController(ctx)
