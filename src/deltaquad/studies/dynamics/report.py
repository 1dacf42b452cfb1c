"""Figures and numbers of docs/dynamics.md: the analytic Delta and serial models against
MuJoCo on the stand. Usage: ``python -m deltaquad.studies.dynamics.report [out_dir]``
(default docs/figures)."""
from __future__ import annotations

import json
import pathlib
import sys
import time

import mujoco

import deltaquad as dq
from deltaquad import sim

from . import validation as V

TILTS = {"level": (0.0, 0.0), "roll20_pitch10": (20.0, 10.0), "roll35": (35.0, 0.0)}


def step_cost(xml: str, n: int = 20000) -> float:
    model = sim.load(xml)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    for _ in range(500):
        mujoco.mj_step(model, data)
    best = 1e9
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(model, data)
        best = min(best, (time.perf_counter() - t0) / n)
    return 1e6 * best


def main(out: pathlib.Path) -> dict:
    import matplotlib.pyplot as plt

    g, m, s = dq.DeltaGeometry(), dq.DeltaInertia(), dq.SerialArm()
    res: dict = {"delta": {}, "serial": {}}
    cases = {}
    for mv in V.MOVES:
        for tn, tilt in TILTS.items():
            c = V.delta_case(g, m, mv, gravity_D=V.tilt_gravity(*tilt))
            cases[(mv, tn)] = c
            res["delta"][f"{mv}/{tn}"] = {k: {w: c[k][w] for w in ("torque", "force", "tau")} for k in dq.delta.MODELS}
            res["delta"][f"{mv}/{tn}"]["loop_violation_mm"] = c["loop_violation_mm"]
        ref = V.delta_case(g, m, mv, options=sim.PhysicsOptions(timestep=1e-5), record_every=100)["run"]
        prod = cases[(mv, "level")]["run"]
        n = min(len(ref.t), len(prod.t))
        res["delta"][f"{mv}/timestep_1ms_vs_10us"] = {
            "torque": V.errors(prod.torque_D[:n], ref.torque_D[:n]), "force": V.errors(prod.force_D[:n], ref.force_D[:n])}
    for mv in V.SERIAL_MOVES:
        for tn, tilt in TILTS.items():
            c = V.serial_case(s, mv, gravity_D=V.tilt_gravity(*tilt))
            res["serial"][f"{mv}/{tn}"] = {w: c[w] for w in ("torque", "force", "tau")}
    opts = sim.PhysicsOptions(timestep=1e-4, energy=True)
    for mv in V.MOVES:
        c = V.delta_case(g, m, mv, options=opts)
        res["delta"][f"{mv}/power_0.1ms"] = V.power_residual(c["run"], c["full"]["reaction"].tau)
        cs = V.serial_case(s, mv if mv in V.SERIAL_MOVES else "thesis_move", options=opts)
        res["serial"][f"{mv}/power_0.1ms"] = V.power_residual(cs["run"], cs["tau_model"])
    res["step_us"] = {"airframe+delta": step_cost(sim.robot_xml("delta", g, m)),
                      "airframe+serial": step_cost(sim.robot_xml(s, m=m))}
    # figure: thesis move and Lissajous, level: truth vs full vs thesis, torque x/y and force z
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex="row")
    for row, mv in enumerate(V.MOVES):
        c = cases[(mv, "level")]
        t = c["run"].t
        for col, (key, j, label) in enumerate((("torque_D", 0, "torque x [mN m]"), ("force_D", 1, "force y [N]"),
                                               ("force_D", 2, "force z [N]"))):
            ax = axes[row, col]
            scale = 1e3 if key == "torque_D" else 1.0
            ax.plot(t, scale * getattr(c["run"], key)[:, j], "k", lw=2.5, label="MuJoCo (truth)")
            for model, style in (("full", "C0--"), ("lumped", "C2:"), ("thesis", "C3-.")):
                ax.plot(t, scale * getattr(c[model]["reaction"], key)[:, j], style, lw=1.3, label=model)
            ax.set_title(f"{mv}: {label}", fontsize=9)
            ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Reaction of the Delta on its base: analytic models vs MuJoCo (level, 1 ms step)")
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "dynamics_validation.png", dpi=110)
    (out / "dynamics_validation.json").write_text(json.dumps(res, indent=1, default=float))
    return res


if __name__ == "__main__":
    import matplotlib

    matplotlib.use("Agg")
    r = main(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "docs/figures"))
    print(json.dumps(r, indent=1, default=lambda x: round(float(x), 4)))
