"""Shared helpers of the simulator tests: run a scenario in memory, streams as arrays."""

from pathlib import Path

from deltaquad.sim.controller import attach, load_controller
from deltaquad.sim.plant import build_plant
from deltaquad.sim.port import STREAMS
from deltaquad.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
HOVER = Path(__file__).resolve().parent / "data" / "hover_now.toml"  # scenarios/hover.toml, no settle
# deterministic calm: perfect sensors, no wind, no radio loss
CALM = ["sensors.perfect=true", "wind.mean=[0,0,0]", "wind.sigma=[0,0,0]", "radio.loss=0.0"]


def run_streams(overrides, scenario=HOVER, plant_out=None):
    """(termination, {stream: (columns, rows)}) of a run of ``scenario`` with ``overrides``."""
    s = load_scenario(scenario, list(overrides))
    p = build_plant(s)
    attach(p.sim, load_controller(s.controller.kind, s.controller.entry, p.context, spec=s.controller))
    n = int(round(s.sim_duration / float(p.model.opt.timestep)))
    p.sim.reserve_logs(n)
    p.sim.reset(p.hover_omega)
    st = p.sim.run(n)
    out = {name: (p.sim.columns(i), p.sim.take(i)) for i, name in enumerate(STREAMS)}
    if plant_out is not None:
        plant_out.append(p)
    return st, out


def col(stream, name):
    c, rows = stream
    return rows[:, c.index(name)]


def during(stream, t0, t1=float("inf")):
    """Rows of ``stream`` with t0 <= t < t1 (times in s, tolerant to the tick's rounding)."""
    t = col(stream, "t")
    return (t >= t0 - 1e-9) & (t < t1 - 1e-9)


def at(stream, name, t):
    """``name`` in the row of ``stream`` at time ``t`` [s] (the row whose tick is t)."""
    tt = col(stream, "t")
    i = int(abs(tt - t).argmin())
    assert abs(tt[i] - t) < 1e-9, f"no row at t = {t}"
    return col(stream, name)[i]
