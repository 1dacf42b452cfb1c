"""Independent numpy reference of the Delta and serial-arm dynamics.

Test-only code (reference implementations written to check the core
live in tests). Derivations in docs/dynamics.md. Plain dicts/floats in, so it
shares nothing with the package but the conventions of docs/conventions.md.

Delta: arm i at azimuth phi_i; radial unit r_i = Rz(phi_i) e_x, hinge axis
u_i = Rz(phi_i) e_y (positive theta turns the upper arm down about +u_i),
B_i = R r_i, E_i = B_i + L (cos th r_i - sin th z), P_i = p + r r_i, s_i = P_i - E_i.
"""
from __future__ import annotations

import numpy as np

PHI = np.deg2rad([-90.0, 30.0, 150.0])
EZ = np.array([0.0, 0.0, 1.0])


def radial(i):
    return np.array([np.cos(PHI[i]), np.sin(PHI[i]), 0.0])


def hinge_axis(i):
    return np.array([-np.sin(PHI[i]), np.cos(PHI[i]), 0.0])


# ----------------------------------------------------------------------------- kinematics
def ik(geo, p):
    """Knee-out inverse kinematics, (3,) -> (3,) rad."""
    th = np.empty(3)
    for i in range(3):
        q = p + (geo["r"] - geo["R"]) * radial(i)
        x, y, z = q @ radial(i), q @ hinge_axis(i), q[2]
        L, l = geo["L"], geo["l"]
        # |q - L (cos th, 0, -sin th)|^2 = l^2  ->  E cos th + F sin th = G
        E, F, G = 2 * L * x, -2 * L * z, x * x + y * y + z * z + L * L - l * l
        rho = np.hypot(E, F)
        th[i] = np.arctan2(F, E) - np.arccos(G / rho)
    return th


def elbow_terms(geo, i, th):
    """Elbow E_i and its first and second derivatives with respect to theta_i."""
    r, L = radial(i), geo["L"]
    E = geo["R"] * r + L * (np.cos(th) * r - np.sin(th) * EZ)
    e1 = L * (-np.sin(th) * r - np.cos(th) * EZ)
    e2 = L * (-np.cos(th) * r + np.sin(th) * EZ)
    return E, e1, e2


def joint_motion(geo, p, v, a):
    """theta, theta_dot, theta_ddot from differentiating |s_i|^2 = l^2 twice."""
    th = ik(geo, p)
    thd, thdd = np.empty(3), np.empty(3)
    for i in range(3):
        E, e1, e2 = elbow_terms(geo, i, th[i])
        s = p + geo["r"] * radial(i) - E
        thd[i] = s @ v / (s @ e1)
        sd = v - e1 * thd[i]
        thdd[i] = (s @ a + sd @ sd - (s @ e2) * thd[i] ** 2) / (s @ e1)
    return th, thd, thdd


def jacobian(geo, p):
    th = ik(geo, p)
    Jp, Jq = np.empty((3, 3)), np.empty(3)
    for i in range(3):
        E, e1, _ = elbow_terms(geo, i, th[i])
        s = p + geo["r"] * radial(i) - E
        Jp[i], Jq[i] = s, s @ e1
    return np.linalg.solve(Jp, np.diag(Jq))


# ----------------------------------------------------------------------------- Delta dynamics
def lumped_inertia(m):
    """Thesis table 3.1 lumping: half of each lower link at the elbow, half on the platform,
    massless rods. Returns an inertia dict usable by `delta_newton_euler`."""
    m2h = 0.5 * m["m2"]
    L = m["L_for_lumping"]
    m1 = m["m1"] + m2h
    return dict(m, m1=m1, l1c=(m["m1"] * m["l1c"] + m2h * L) / m1, I1=m["I1"] + m2h * L * L,
                m2=0.0, I2=0.0, mp=m["mp"] + 3 * m2h)


def delta_newton_euler(geo, m, p, v, a, g, couples=True):
    """Newton-Euler of every body (docs/dynamics.md, section 2).

    Returns tau (3,), force_D (3,), torque_D (3,) about the D origin, plus the internal
    forces (rod tension T, parallelogram couples kappa)."""
    th, thd, thdd = joint_motion(geo, p, v, a)
    L, l = geo["L"], geo["l"]
    M = m["mp"] + m["mpl"]
    cp = p + m["mpl"] * m["off"] / M if M > 0 else p.copy()
    rows = []
    fperp_sum = np.zeros(3)
    mom_perp = np.zeros(3)
    S = np.empty((3, 3))
    W = np.empty((3, 3))
    for i in range(3):
        E, e1, e2 = elbow_terms(geo, i, th[i])
        P = p + geo["r"] * radial(i)
        s = P - E
        Ed, Edd = e1 * thd[i], e1 * thdd[i] + e2 * thd[i] ** 2
        sd, sdd = v - Ed, a - Edd
        a2 = 0.5 * (Edd + a)
        wd = np.cross(s, sdd) / l**2          # rod angular acceleration (no spin)
        # moment of the rod about E: s x f_P = I2 wd + s/2 x m2 (a2 - g)
        Mr = m["I2"] * wd + np.cross(0.5 * s, m["m2"] * (a2 - g))
        fperp = np.cross(Mr, s) / l**2
        S[:, i] = s / l
        W[:, i] = np.cross(hinge_axis(i), s / l)
        fperp_sum += fperp
        mom_perp += np.cross(P - cp, fperp)
        rows.append(dict(E=E, P=P, s=s, a2=a2, Edd=Edd, fperp=fperp, i=i))
    # platform: sum(-f_P) + M g = M a, f_P = T s_hat + f_perp
    T = np.linalg.solve(S, -M * (a - g) - fperp_sum)
    # platform moments about its CoM: sum (P - cp) x (-f_P) + sum kappa w = 0
    mom = mom_perp + sum(np.cross(rows[i]["P"] - cp, T[i] * S[:, i]) for i in range(3))
    kappa = np.linalg.solve(W, mom) if couples else np.zeros(3)
    tau = np.empty(3)
    F = np.zeros(3)
    Tq = np.zeros(3)
    for rw in rows:
        i = rw["i"]
        u, B = hinge_axis(i), geo["R"] * radial(i)
        fP = T[i] * S[:, i] + rw["fperp"]
        fE = m["m2"] * (rw["a2"] - g) - fP
        c1 = B + m["l1c"] / L * (rw["E"] - B)
        a1 = m["l1c"] / L * rw["Edd"]
        # hinge axis moment: tau + u.[(E-B) x (-fE)] + u.[(c1-B) x m1 g] = I1 thdd
        tau[i] = m["I1"] * thdd[i] + u @ np.cross(rw["E"] - B, fE) - u @ np.cross(c1 - B, m["m1"] * g)
        FB = m["m1"] * (a1 - g) + fE                     # base -> upper arm at the hinge
        Mb_plus_tau = (np.cross(rw["E"] - B, fE) + kappa[i] * W[:, i]
                       - np.cross(c1 - B, m["m1"] * g) + m["I1"] * thdd[i] * u)
        F += -FB
        Tq += np.cross(B, -FB) - Mb_plus_tau
    return dict(tau=tau, force_D=F, torque_D=Tq, T=T, kappa=kappa, theta=th, thd=thd, thdd=thdd)


def delta_momentum_wrench(geo, m, p, v, a, g):
    """Base wrench as weight minus rate of change of momentum of every moving body."""
    th, thd, thdd = joint_motion(geo, p, v, a)
    L, l = geo["L"], geo["l"]
    M = m["mp"] + m["mpl"]
    F = M * (g - a)
    cp = p + m["mpl"] * m["off"] / M
    Tq = np.cross(cp, M * (g - a))
    for i in range(3):
        E, e1, e2 = elbow_terms(geo, i, th[i])
        B, u = geo["R"] * radial(i), hinge_axis(i)
        Edd = e1 * thdd[i] + e2 * thd[i] ** 2
        c1 = B + m["l1c"] / L * (E - B)
        a1 = m["l1c"] / L * Edd
        F += m["m1"] * (g - a1)
        Tq += np.cross(c1, m["m1"] * (g - a1)) - (m["I1"] - m["m1"] * m["l1c"] ** 2) * thdd[i] * u
        P = p + geo["r"] * radial(i)
        s, sdd = P - E, a - Edd
        c2, a2 = 0.5 * (E + P), 0.5 * (Edd + a)
        F += m["m2"] * (g - a2)
        Tq += np.cross(c2, m["m2"] * (g - a2)) - m["I2"] * np.cross(s, sdd) / l**2
    return dict(force_D=F, torque_D=Tq)


def delta_thesis(geo, m, p, v, a, g):
    """Thesis simplified model: eq. 3.7/3.8 torques (lumped), base torque eq. 3.9 = reaction
    of the actuator torques only, base force = weight minus inertia of the lumped masses."""
    ml = lumped_inertia(dict(m, L_for_lumping=geo["L"]))
    r = delta_newton_euler(geo, ml, p, v, a, g)
    Tq = -sum(r["tau"][i] * hinge_axis(i) for i in range(3))
    return dict(tau=r["tau"], force_D=r["force_D"], torque_D=Tq)


def delta_lumped(geo, m, p, v, a, g):
    ml = lumped_inertia(dict(m, L_for_lumping=geo["L"]))
    return delta_newton_euler(geo, ml, p, v, a, g)


def batch(fn, geo, m, P, V, A, G):
    out = [fn(geo, m, P[k], V[k], A[k], G[k] if np.ndim(G) == 2 else G) for k in range(len(P))]
    return {key: np.array([o[key] for o in out]) for key in ("force_D", "torque_D")} | (
        {"tau": np.array([o["tau"] for o in out])} if "tau" in out[0] else {})


# ----------------------------------------------------------------------------- serial arm
def rot_z(q):
    c, s = np.cos(q), np.sin(q)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot_y(q):
    c, s = np.cos(q), np.sin(q)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def serial_frames(sp, q):
    """Link frames (R_D_k, o_D_k) and joint axes in D. Link 1 turns about z at the origin;
    link 2 about its y at (0,0,-d1); link 3 about its y at (a2,0,0) of link 2."""
    R1 = rot_z(q[0])
    o1 = np.zeros(3)
    R2 = R1 @ rot_y(q[1])
    o2 = o1 + R1 @ np.array([0, 0, -sp["d1"]])
    R3 = R2 @ rot_y(q[2])
    o3 = o2 + R2 @ np.array([sp["a2"], 0, 0])
    tip = o3 + R3 @ np.array([sp["a3"], 0, 0])
    axes = [R1 @ EZ, R1 @ np.array([0, 1.0, 0]), R2 @ np.array([0, 1.0, 0])]
    return [(R1, o1), (R2, o2), (R3, o3)], axes, tip


def serial_bodies(sp, q, qd, qdd):
    """World (D) kinematics of each link's CoM by direct differentiation (not RNEA)."""
    frames, axes, _ = serial_frames(sp, q)
    w = np.zeros(3)
    wd = np.zeros(3)
    out = []
    for k in range(3):
        R, o = frames[k]
        w_prev, wd_prev = w, wd
        w = w_prev + axes[k] * qd[k]
        wd = wd_prev + axes[k] * qdd[k] + np.cross(w_prev, axes[k] * qd[k])
        out.append(dict(R=R, o=o, w=w, wd=wd))
    # linear accelerations of the frame origins and CoMs
    ao = np.zeros(3)
    res = []
    for k in range(3):
        R, o, w, wd = out[k]["R"], out[k]["o"], out[k]["w"], out[k]["wd"]
        if k > 0:
            Rp, op, wp, wdp = out[k - 1]["R"], out[k - 1]["o"], out[k - 1]["w"], out[k - 1]["wd"]
            d = o - op
            ao = ao + np.cross(wdp, d) + np.cross(wp, np.cross(wp, d))
        rc = R @ sp["com"][k]
        ac = ao + np.cross(wd, rc) + np.cross(w, np.cross(w, rc))
        Ic = R @ np.diag(sp["inertia"][k]) @ R.T
        res.append(dict(c=o + rc, ac=ac, w=w, wd=wd, Ic=Ic, m=sp["mass"][k], R=R, o=o, ao=ao))
    return res, axes, frames


def serial_momentum(sp, q, qd, qdd, g):
    """Serial arm: base wrench (weight minus momentum rate, payload at the tip) and, by
    virtual power over each joint, the torques: tau_j = sum over bodies beyond j of
    axis_j . [(c - o_j) x m (a - g) + dH_c/dt]."""
    bodies, axes, frames = serial_bodies(sp, q, qd, qdd)
    _, _, tip = serial_frames(sp, q)
    # payload: point mass at the tip, rigid with link 3
    b3 = bodies[2]
    rt = tip - b3["o"]
    at = b3["ao"] + np.cross(b3["wd"], rt) + np.cross(b3["w"], np.cross(b3["w"], rt))
    items = []
    for k, b in enumerate(bodies):
        Hd = b["Ic"] @ b["wd"] + np.cross(b["w"], b["Ic"] @ b["w"])
        items.append((k, b["m"], b["c"], b["ac"], Hd))
    items.append((2, sp["mpl"], tip, at, np.zeros(3)))
    F = np.zeros(3)
    Tq = np.zeros(3)
    tau = np.zeros(3)
    for k, mk, c, ac, Hd in items:
        F += mk * (g - ac)
        Tq += np.cross(c, mk * (g - ac)) - Hd
        for j in range(k + 1):
            oj = frames[j][1]
            tau[j] += axes[j] @ (np.cross(c - oj, mk * (ac - g)) + Hd)
    return dict(tau=tau, force_D=F, torque_D=Tq, tip=tip)
