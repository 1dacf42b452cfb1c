"""Fly one flight scenario in the simulator: write the log (Parquet, incrementally) and
``metrics.json`` (strict JSON).

Python sets up, then advances the C++ loop in chunks (``logging.chunk_s`` of simulated
time), appending each chunk's log rows to the Parquet writer and updating the progress
bar. The rows become Parquet parts (one per stream, logio) every ``logging.part_s`` of
simulated time (whole chunks), sooner when ``logging.part_wall_s`` of wall time has passed
since the last part (a slow run; checked at the end of each chunk), and at the end; the
pending rows are written on any exit (an error in the loop or after it, Ctrl-C), and a
failed part fails the run (raised, no metrics.json). The flight ends at the duration (the
settle hover and the experiment) or cleanly on an empty battery, a crash, an overload, a
landing or a MuJoCo warning (``termination`` in metrics.json, docs/robustness.md). An arm setpoint outside the workspace is an error when
the scenario is loaded (deltaquad.trajectory), before anything flies.

Metrics cover the experiment window (sim time from ``trajectory.settle`` to the end:
experiment time t >= 0) unless the scenario says ``trajectory.metrics = "whole_run"``;
``whole_run`` in metrics.json holds the same figures over the whole flight, as the C++
loop accumulates them. The window's figures come from the truth and battery streams:
position error against the reference (the setpoint table interpolated as the plant does),
attitude error against the reference yaw (the rotation angle of q_ref^-1 q_WB).
A controller on the emulated microcontroller (``controller.impl = "mcu"``) whose link
fails ends the flight with the fault's reason (``mcu_timeout``, ``mcu_exited``, ...) and
``termination_detail``; the log so far is kept.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from .controller import attach, load_controller
from .logio import LogWriter
from .outcome import dumps, prepare_out, strict_json
from .mcu import McuLinkError
from .plant import build_plant
from .port import STREAMS
from .scenario import Scenario, ScenarioError, scenario_to_dict
from .world import world_geoms

TERMINATION = {0: "completed", 1: "battery_empty", 2: "crashed", 3: "mujoco_warning", 4: "nonfinite",
               5: "overloaded"}

#: The health monitor's telemetry flag bits (core/include/dq/health.hpp).
HEALTH_FLAGS = {"battery_low": 1 << 24, "arm_silent": 1 << 25, "arm_stuck": 1 << 26, "arm_frozen": 1 << 27,
                "imu_lost": 1 << 28, "landing": 1 << 29, "hold": 1 << 22, "radio_lost": 1 << 23,
                "imu_stuck": 1 << 30, "mocap_lost": 1 << 31}


def _window_metrics(truth: np.ndarray, battery: np.ndarray, table: np.ndarray, t0: float) -> dict:
    """Position, attitude and battery figures over sim time >= ``t0`` (module doc)."""
    tr = truth[truth[:, 0] >= t0 - 1e-9]
    bt = battery[battery[:, 0] >= t0 - 1e-9]
    if len(tr) == 0:
        return {}
    t = tr[:, 0]
    ref = np.column_stack([np.interp(t, table[:, 0], table[:, 1 + i]) for i in range(3)])
    yaw = np.interp(t, table[:, 0], table[:, 7])
    e_pos = np.linalg.norm(tr[:, 1:4] - ref, axis=1)
    q = tr[:, 7:11]
    h = 0.5 * yaw
    # q_ref^-1 q, q_ref = (cos h, 0, 0, sin h): its rotation angle 2 atan2(|vec|, |w|)
    w = np.cos(h) * q[:, 0] + np.sin(h) * q[:, 3]
    vec = np.column_stack([np.cos(h) * q[:, 1] + np.sin(h) * q[:, 2], np.cos(h) * q[:, 2] - np.sin(h) * q[:, 1],
                           np.cos(h) * q[:, 3] - np.sin(h) * q[:, 0]])
    ang = 2.0 * np.arctan2(np.linalg.norm(vec, axis=1), np.abs(w))
    out = {"max_position_error_m": float(e_pos.max()),
           "rms_attitude_error_deg": math.degrees(float(np.sqrt(np.mean(ang**2)))),
           "max_attitude_error_deg": math.degrees(float(ang.max()))}
    if len(bt):
        out["energy_used_J"] = float(bt[-1, 4] - (battery[battery[:, 0] < t0 - 1e-9][-1, 4]
                                                  if (battery[:, 0] < t0 - 1e-9).any() else 0.0))
        out["battery_voltage_min_V"] = float(bt[:, 1].min())
    return out


def run_scenario(s: Scenario, out: str | Path | None = None, *, controller=None, progress: bool = False,
                 profile: bool = False, observer=None, model=None, objects=(),
                 max_time: float | None = None, overwrite: bool = False) -> dict:
    """Run ``s``; write ``out``/log and ``out``/metrics.json if ``out`` is given.
    ``controller``: an object with ``step(inp, out)`` (else made from ``s.controller``).
    ``profile``: add the loop's time split (MuJoCo, controller, C++ loop, Python side).
    ``observer``: an object with ``every_s`` [s] and ``__call__(plant)``, called at the start
    and every ``every_s`` of simulated time (the loop then runs in chunks of that length);
    it may read ``plant.model``/``plant.data`` (e.g. contacts) and must not write them.
    ``model``: a prebuilt MuJoCo model of the scene (else ``build_model(s)``).
    ``objects``: extra world shapes for the viewers, not in the physics (deltaquad.sim.world);
    with the scene's static geoms they go to log/meta.json as ``world``.
    ``max_time``: cap on the simulated time [s] (settle included).
    ``s.disturbance`` is applied by the plant (SimConfig.dist_tick).
    ``out`` must be empty or absent; a previous run there is cleared first with ``overwrite``
    (outcome.prepare_out). ``termination`` is ``completed`` only when the whole scenario was
    flown."""
    if max_time is not None and not (max_time > 0 and math.isfinite(max_time)):
        raise ScenarioError(f"--duration = {max_time!r} is invalid: must be a finite time > 0 s")
    if out is not None:
        out = prepare_out(out, overwrite)
    plant = build_plant(s, model, profile=profile)
    ctrl = controller if controller is not None else load_controller(s.controller.kind, s.controller.entry,
                                                                    plant.context, spec=s.controller)
    try:
        return _run(s, plant, ctrl, out, progress, profile, observer, objects, max_time)
    finally:
        if controller is None and hasattr(ctrl, "close"):
            ctrl.close()  # the emulator of controller.impl = "mcu": stopped and waited for


def _run(s, plant, ctrl, out, progress, profile, observer, objects, max_time) -> dict:
    sim = plant.sim
    attach(sim, ctrl)
    dt = float(plant.model.opt.timestep)
    sim_time = s.sim_duration if max_time is None else min(s.sim_duration, max_time)
    n_total = int(round(sim_time / dt))
    chunk = max(1, int(round(s.logging.chunk_s / dt)))
    part = chunk * max(1, int(round(s.logging.part_s / s.logging.chunk_s)))  # ticks per Parquet part
    sim.reserve_logs(chunk)
    sim.reset(plant.hover_omega)
    obs_every = max(1, int(round(observer.every_s / dt))) if observer is not None else None
    if observer is not None:
        observer(plant)
    columns = [sim.columns(i) for i in range(len(STREAMS))]
    tel = STREAMS.index("telemetry")
    flag_col = columns[tel].index("flags")
    health = 0  # every telemetry flag the flight code raised (health monitor bits 22..31)
    health_first: dict[str, float] = {}  # health flag -> sim time it was first raised [s]
    writer = None
    if out is not None:
        world = world_geoms(plant.model) + [dict(o) for o in objects]
        reference = plant.setpoints[:, :4].tolist()  # sim time, position in W (summary, fault runs)
        writer = LogWriter(out, {"scenario": scenario_to_dict(s), "world": world, "reference": reference,
                                 "planned_sim_time_s": s.sim_duration},
                           background=True)
    i_truth, i_bat = STREAMS.index("truth"), STREAMS.index("battery")
    kept = {i_truth: [], i_bat: []}  # truth (t, p, v, q) and battery (t, V, I, soc, E) for the window
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(sim_time, 3), unit="sim s", file=sys.stderr, dynamic_ncols=True,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}{postfix}]")
    status = 0
    fault = None
    wall0 = time.perf_counter()
    wall_cut = wall0  # wall time of the last Parquet part
    state0 = sim.state()
    done = 0
    try:
        while done < n_total and status == 0 and fault is None:
            n = min(chunk - done % chunk, n_total - done)
            if obs_every is not None:
                n = min(n, obs_every - done % obs_every)
            try:
                status = sim.run(n)
            except McuLinkError as e:
                fault = e  # the rows logged before the failed step are written below
            done = sim.tick
            if fault is None and obs_every is not None and done % obs_every == 0:
                observer(plant)
            if fault is None and done % chunk and done < n_total and status == 0:
                continue  # logs are taken on whole chunks (parts are made of whole chunks)
            for i, name in enumerate(STREAMS):
                rows = sim.take(i)
                if i == tel and len(rows):
                    fl = np.nan_to_num(rows[:, flag_col]).astype(np.int64)
                    health |= int(np.bitwise_or.reduce(fl))
                    for flag, bit in HEALTH_FLAGS.items():
                        if flag not in health_first and health & bit:
                            health_first[flag] = float(rows[np.argmax((fl & bit) != 0), 0])
                if i in kept and len(rows):
                    kept[i].append(np.array(rows[:, :11] if i == i_truth else rows[:, :5]))
                if writer is not None:
                    writer.append(name, columns[i], rows)
            if writer is not None and done < n_total and status == 0 and fault is None:
                now = time.perf_counter()
                if done % part == 0 or now - wall_cut >= s.logging.part_wall_s:
                    writer.cut()  # the rows since the last part: one part per stream (the end's: at close)
                    wall_cut = now
            if bar is not None:
                el = time.perf_counter() - wall0
                bar.set_postfix_str(f"{sim.time / max(el, 1e-9):.0f}x real time")
                bar.update(round(sim.time - bar.n, 3))
        wall = time.perf_counter() - wall0
        if bar is not None:
            bar.close()
        st = sim.state()
        termination = TERMINATION[status]
        if termination == "overloaded" and health & HEALTH_FLAGS["landing"]:
            termination = "landed"  # below its reference because the flight code chose to land
        whole = {"max_position_error_m": st["max_position_error"],
                 "rms_attitude_error_deg": math.degrees(math.sqrt(st["sum_sq_attitude_error"] / max(st["ticks"], 1))),
                 "max_attitude_error_deg": math.degrees(st["max_attitude_error"]),
                 "energy_used_J": st["energy_J"], "battery_voltage_min_V": st["min_voltage"]}
        t_win = s.settle if s.trajectory.spec.get("metrics", "experiment") == "experiment" else 0.0
        stack = {i: np.concatenate(v) if v else np.zeros((0, 11 if i == i_truth else 5)) for i, v in kept.items()}
        win = _window_metrics(stack[i_truth], stack[i_bat], plant.setpoints, t_win)
        if not win:  # stopped (or capped) before the experiment began: the whole run
            t_win = 0.0
            win = _window_metrics(stack[i_truth], stack[i_bat], plant.setpoints, t_win)
        window = {"from_sim_s": t_win, "to_sim_s": sim.time, "settle_s": s.settle,
                  "what": "experiment (experiment time t = sim time - settle >= 0)" if t_win > 0 else "whole run"}
        metrics = {
            "scenario": s.name,
            "seed": s.seed,
            "termination": fault.reason if fault is not None else termination,
            "sim_time_s": sim.time,
            "wall_time_s": wall,
            "real_time_factor": sim.time / wall if wall > 0 else math.inf,
            "metrics_window": window,
            **{**whole, **win},
            "charge_used_C": st["charge_C"],
            "battery_loss_J": st["loss_J"],
            "battery_voltage_end_V": st["voltage"],
            "soc_start": state0["soc"],
            "soc_end": st["soc"],
            "radio_packets_sent": st["radio_sent"],
            # the ground truth: packets that never arrived (a sequence-gap count sees no loss
            # when nothing arrives at all); the vehicle's own gap count is radio_packets_lost_seen
            "radio_packets_lost": st["radio_dropped_in_air"],
            "radio_packets_lost_seen": st["radio_lost"],
            "radio_packets_late": st["radio_late"],
            "mocap_fixes": st["mocap_delivered"],
            "mujoco_warnings": st["mujoco_warnings"],
            "physics_hz": 1.0 / dt,
            "control_hz": s.rates.control_hz,
            "log_rows": dict(writer.rows) if writer is not None else {},
            "log_rows_dropped": {name: sim.dropped(i) for i, name in enumerate(STREAMS) if sim.dropped(i)},
        }
        metrics["health"] = [name for name, bit in HEALTH_FLAGS.items() if health & bit]
        metrics["health_first_s"] = {name: health_first[name] for name in metrics["health"]}
        metrics["whole_run"] = whole
        if fault is not None:
            metrics["termination_detail"] = str(fault)
        if profile:
            metrics["profile"] = {"seconds_mujoco": st["seconds_mujoco"], "seconds_controller": st["seconds_controller"],
                                  "seconds_cpp_loop": st["seconds_total"], "seconds_wall": wall,
                                  "contact_gated_ticks": st["contact_gated_ticks"]}  # seconds_mujoco: with the gate's test
        if writer is not None:
            writer.close()
            tmp = out / ".metrics.json.tmp"
            tmp.write_text(dumps(metrics))
            os.replace(tmp, out / "metrics.json")  # whole or absent: absent means the run was cut short
        return strict_json(metrics)
    finally:
        if writer is not None and not writer.closed:
            # interrupted (a Python controller's error, Ctrl-C, an error in the metrics): the rows
            # taken so far go to disk; the interruption is what is raised (a failed log part is
            # raised by the first writer call after it, the loop's or the close above)
            with contextlib.suppress(Exception):
                writer.close()


__all__ = ["run_scenario", "TERMINATION"]
