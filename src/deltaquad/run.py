"""``deltaquad run FILE --out DIR [--duration S] [--seed N] [--set key=value ...]``: run any
scenario file, by path or by its shipped name (``ch6/6.5-ctf_l1``), dispatching on what it is
(docs/scenarios.md):

* a **flight** (simulator scenario): flown; ``DIR`` gets the log, ``metrics.json`` and the
  quick-look figure ``quicklook.png`` (:mod:`deltaquad.sim.quicklook`);
* a **planner mission** (a ``[mission]`` table): planned; the thesis 6.2 missions of the
  planar vehicle are planned only (``metrics.json`` and the mission figure); a mission of
  the vehicle itself (the quad with its Delta in 3-D) is planned and then flown with
  :data:`MISSION_FLIGHT` (``DIR/flight`` holds the flight).

``--duration S`` caps the simulated time (settle included) of a flight, the planned time
(``settings.t_max``) of a mission. ``--set`` overrides a field of the file by its dotted
path (for a mission of the vehicle: of the mission). ``--out`` must be empty or absent
unless ``--overwrite`` (a previous run there is cleared first). ``metrics.json`` is strict
JSON (a figure that does not exist is ``null``). Exit code 0 when the run did what the file
asks (a flight ``completed``; a mission planned), 1 otherwise, 2 on a bad input or a full disk.
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

#: The flight that flies a mission of the vehicle (its plan as the trajectory): the
#: controller of the shelf pick (pick_shelf_flight.toml), every sensor model on.
MISSION_FLIGHT = {
    "arm": "delta",
    "trajectory": {"settle": 2.0},
    "controller": {"kind": "ctf_l1", "ee_hold": True, "ee_max_correction": 0.04},
    "payload": {"mass": 0.0},
}
MISSION_HOLD_S = 3.0  # s of hover at the goal after the plan ends


def _write_json(path: Path, data: dict) -> None:
    from .sim.outcome import dumps

    path.write_text(dumps(data))


def fly_flight(raw: dict, path: Path, out: Path, *, overrides=(), max_time=None, progress=False,
               plans=None, overwrite: bool = False) -> dict:
    """Fly a flight's tables; write the log, metrics.json and the quick-look figure."""
    from .scenarios import scenario_name
    from .sim.quicklook import plot_run
    from .sim.runner import run_scenario
    from .sim.scenario import scenario_from_dict

    s = scenario_from_dict(raw, list(overrides), base_dir=path.parent, name=scenario_name(path), plans=plans)
    m = run_scenario(s, out, progress=progress, max_time=max_time, overwrite=overwrite)
    m["figure"] = plot_run(out).name
    _write_json(out / "metrics.json", m)
    return m


def plan_mission(raw: dict, path: Path, out: Path, *, overrides=(), max_time=None, progress=False,
                 overwrite: bool = False) -> dict:
    """Plan a mission; fly it when it is a mission of the vehicle (module doc)."""
    from .scenarios import mission_kind
    from .sim.outcome import prepare_out
    from .sim.scenario import apply_overrides

    if mission_kind(raw) == "pick_place":  # --seed and --metrics-window are the flight's
        overrides = [f"flight.{o}" if o.split("=", 1)[0].strip() in ("seed", "trajectory.metrics") else o
                     for o in overrides]
    raw = apply_overrides(copy.deepcopy(raw), list(overrides))
    if mission_kind(raw) == "pick_place":
        return fly_pick_place(raw, path, out, max_time=max_time, progress=progress, overwrite=overwrite)
    if max_time is not None:
        st = raw.setdefault("settings", {})
        if isinstance(st, dict):
            st["t_max"] = min(float(st.get("t_max", max_time)), float(max_time))
    out = prepare_out(out, overwrite)
    if mission_kind(raw) == "planar":
        from .plan.metrics import mission_metrics
        from .plan.planner import plan
        from .plan.scenario import mission_from_dict
        from .studies.planar.figures import plot_mission, save_figure

        mission = mission_from_dict(raw, str(path))
        result = plan(mission)
        m = {"scenario": mission.name, "kind": "mission (planar, thesis 6.2)", "termination": "planned",
             **mission_metrics(mission, result)}
        save_figure(plot_mission(mission, result), out, "mission")
        m["figure"] = "mission.png"
        _write_json(out / "metrics.json", m)
        return m
    from .plan.pick_scenario import flight_reference, pick_from_dict
    from .plan.planner import plan

    sc = pick_from_dict(raw, str(path))
    result = plan(sc.mission)
    ref = flight_reference(sc, result)
    goal_err = float(((ref.x_W[-1] - sc.grasp) ** 2).sum() ** 0.5)
    m = {"scenario": sc.mission.name, "kind": "mission of the vehicle: planned, then flown",
         "plan_status": result.status, "plan_time_s": float(result.t[-1]),
         "reference_duration_s": float(ref.t[-1] - ref.t[0]), "reference_goal_error_m": goal_err,
         "reference_min_clearance_m": float(sc.gap(ref.s_W).min())}
    key = str(path)
    flight = {**MISSION_FLIGHT, "name": f"{sc.mission.name}-flight",
              "trajectory": {**MISSION_FLIGHT["trajectory"],
                             "vehicle": {"segments": [{"plan": key},
                                                      {"profile": "hold", "duration": MISSION_HOLD_S}]},
                             "arm": {"segments": [{"plan": key}]}}}
    fm = fly_flight(flight, path, out / "flight", max_time=max_time, progress=progress, plans={key: (ref, sc)})
    m.update({"termination": fm["termination"], "flight": {k: fm[k] for k in (
        "termination", "sim_time_s", "max_position_error_m", "rms_attitude_error_deg", "energy_used_J",
        "metrics_window")}})
    _write_json(out / "metrics.json", m)
    return m


def fly_pick_place(raw: dict, path: Path, out: Path, *, max_time=None, progress=False,
                   overwrite: bool = False) -> dict:
    """Plan a pick-and-place mission, fly it (``OUT/flight``) and judge it: ``OUT/metrics.json``
    (the mission's termination and metrics, docs/missions.md) and ``OUT/mission.png``.
    ``--duration`` caps the flight's simulated time (a mission cut short is ``mission_failed``)."""
    from .plan.pick_place import pick_place_from_dict, plan_pick_place
    from .sim.mission import flown_plan, fly_mission
    from .sim.outcome import prepare_out
    from .studies.pick_place.figures import plot_mission

    mp = plan_pick_place(pick_place_from_dict(raw, str(path)))
    out = prepare_out(out, overwrite)
    fm, jm = fly_mission(mp, str(path), path.parent, out / "flight", max_time=max_time, progress=progress)
    m = {"scenario": mp.mission.name, "kind": "pick-and-place mission: planned, flown and judged", "arm": jm["arm"],
         **jm, "legs": [{"name": g.name, "t0": g.t0, "t1": g.t1} for g in mp.legs],
         "plans": {k: {"status": r.status, "time_s": float(r.t[-1])} for k, r in mp.plans.items()},
         "flight": {k: fm.get(k) for k in ("termination", "sim_time_s", "wall_time_s", "max_position_error_m",
                                            "rms_attitude_error_deg", "energy_used_J", "metrics_window")}}
    # the references the arm flew (the serial arm's are offset from the Delta's plan)
    plot_mission(flown_plan(mp, jm["arm"])[0], out / "flight", out / "mission.png", arm=jm["arm"])
    m["figure"] = "mission.png"
    _write_json(out / "metrics.json", m)
    return m


def run_file(name: str | Path, out: str | Path, *, overrides=(), max_time: float | None = None,
             progress: bool = False, overwrite: bool = False) -> dict:
    """Run the scenario file ``name`` (path or shipped name) into ``out``; its metrics."""
    from .scenarios import find, kind, read

    path = find(name)
    raw = read(path)
    out = Path(out)
    if kind(raw) == "mission":
        return plan_mission(raw, path, out, overrides=overrides, max_time=max_time, progress=progress,
                            overwrite=overwrite)
    return fly_flight(raw, path, out, overrides=overrides, max_time=max_time, progress=progress,
                      overwrite=overwrite)


def add_parsers(sub) -> None:
    """Register ``run`` and ``plot`` on the CLI's subparsers."""
    p = sub.add_parser("run", help="run a scenario file (a flight, or a planner mission) by path or shipped name")
    p.add_argument("scenario", help="scenario file (TOML) or shipped name, e.g. ch6/6.5-ctf_l1")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--duration", type=float, help="cap on the simulated time [s] (settle included), "
                   "or on the planned time of a mission")
    p.add_argument("--seed", type=int, help="random seed (overrides the scenario's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a scenario field by its dotted path, e.g. --set wind.mean=[2,0,0]")
    p.add_argument("--metrics-window", choices=("experiment", "whole_run"),
                   help="metrics over the experiment (after the settle; default) or the whole run")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (there is none either when stderr is not a terminal)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a previous run in --out (cleared first); without it a non-empty --out is refused")
    p.set_defaults(func=_cmd_run)
    q = sub.add_parser("plot", help="redraw the quick-look figure of a run directory")
    q.add_argument("run_dir", help="a directory written by deltaquad run")
    q.add_argument("--out", help="figure file (default RUN_DIR/quicklook.png)")
    q.set_defaults(func=_cmd_plot)


def _cmd_run(args: argparse.Namespace) -> int:
    from .scenarios import ScenarioFileError
    from .sim.outcome import os_error_message
    from .sim.mcu import McuLinkError
    from .sim.scenario import ScenarioError

    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    if args.metrics_window is not None:
        overrides.append(f"trajectory.metrics={args.metrics_window!r}")
    try:
        m = run_file(args.scenario, args.out, overrides=overrides, max_time=args.duration,
                     progress=not args.no_progress and sys.stderr.isatty(), overwrite=args.overwrite)
    except (ScenarioError, ScenarioFileError, FileNotFoundError, ValueError, McuLinkError) as e:
        print(f"deltaquad run: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # the disk filled up or --out went away during the run
        print(f"deltaquad run: {os_error_message(Path(args.out), e)}", file=sys.stderr)
        return 2
    if "sim_time_s" in m:
        w = m["metrics_window"]

        def f(key: str, spec: str, scale: float = 1.0) -> str:
            v = m.get(key)
            return "n/a" if v is None else format(v * scale, spec)

        print(f"run: {m['termination']} after {m['sim_time_s']:.2f} s sim in {m['wall_time_s']:.2f} s wall "
              f"({f('real_time_factor', '.0f')}x real time); over the {w['what']}: max position error "
              f"{f('max_position_error_m', '.1f', 1000)} mm, rms attitude error {f('rms_attitude_error_deg', '.2f')} deg, "
              f"energy {f('energy_used_J', '.0f')} J, V_min {f('battery_voltage_min_V', '.2f')} V, "
              f"radio lost {m['radio_packets_lost']}; wrote {args.out}")
        if "termination_detail" in m:
            print(f"run: {m['termination_detail']}", file=sys.stderr)
        return 0 if m["termination"] == "completed" else 1
    print(f"run: mission {m['scenario']} {m['termination']}; wrote {args.out}")
    if "place_error_mm" in m:  # a pick-and-place mission: its figures
        def mm(key: str) -> str:
            v = m.get(key)
            return "n/a" if v is None else f"{v:.1f} mm"

        print(f"run: grasped {m['grasped']}, placed {m['placed']} ({mm('place_error_mm')} from the target); end "
              f"effector {mm('ee_world_error_grasp_mm')} / {mm('ee_world_error_place_mm')} off its plan over the "
              f"grasp / place; vehicle error up to {mm('max_vehicle_tracking_error_mm')}; take-off sag "
              f"{mm('takeoff_sag_mm')}; {m['unplanned_contacts']} unplanned contacts")
    if m["termination"] == "mission_failed":
        print(f"run: failed in leg {m['failed_leg']}: {m['failure_reason']}", file=sys.stderr)
    return 0 if m["termination"] in ("planned", "completed") else 1


def _cmd_plot(args: argparse.Namespace) -> int:
    from .sim.quicklook import plot_run

    try:
        path = plot_run(args.run_dir, args.out)
    except (FileNotFoundError, OSError, ValueError) as e:
        print(f"deltaquad plot: {e}", file=sys.stderr)
        return 2
    print(f"plot: wrote {path}")
    return 0


__all__ = ["run_file", "fly_flight", "plan_mission", "add_parsers", "MISSION_FLIGHT"]
