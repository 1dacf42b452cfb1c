"""``deltaquad reproduce``: the thesis' results, one command.

Runs each experiment in turn, adds its section to the report as soon as it
finishes (``DIR/index.md`` with figures as PNG and SVG, ``DIR/metrics.json``),
and shows progress. ``quick=True`` runs shortened versions (for tests).

The output directory is the reproduction's own: it must be empty or absent, or hold
an earlier reproduction, which ``overwrite=True`` clears first (:func:`prepare_report_out`).
"""

from __future__ import annotations

import shutil
import sys
import time
from pathlib import Path
from typing import Callable

import numpy as np

from deltaquad.analysis.report import Report, Section, markdown_table

Experiment = Callable[[Path, bool], tuple[Section, dict]]
_PROGRESS = True  # inner progress bars (set by reproduce())
#: Written first into the output directory: it marks a reproduction, finished or not.
MARKER = ".deltaquad-reproduction"


def prepare_report_out(out_dir: str | Path, overwrite: bool = False) -> Path:
    """Create ``out_dir`` for a reproduction and mark it; OutputDirError (a ScenarioError)
    when it is a file, is not empty (without ``overwrite``), or is not empty and holds no
    earlier reproduction (never cleared, even with ``overwrite``)."""
    from deltaquad.sim.outcome import OutputDirError, os_error_message, prepare_out

    p = Path(out_dir)
    try:
        if p.exists() and not p.is_dir():
            raise OutputDirError(f"--out {str(p)!r} is a file, not a directory")
        if p.is_dir() and any(p.iterdir()):
            if not ((p / MARKER).is_file() or ((p / "index.md").is_file() and (p / "metrics.json").is_file())):
                raise OutputDirError(f"--out {str(p)!r} is not empty and holds no reproduction (no {MARKER}, "
                                     "index.md or metrics.json): choose another directory (it is not cleared, "
                                     "even with --overwrite)")
            if not overwrite:
                raise OutputDirError(f"--out {str(p)!r} holds an earlier reproduction: give --overwrite to "
                                     "replace it, or choose another directory")
            # the marker last: a clear cut short still leaves the directory a reproduction's
            for c in sorted(p.iterdir(), key=lambda c: c.name == MARKER):
                if c.is_dir() and not c.is_symlink():
                    shutil.rmtree(c)
                else:
                    c.unlink()
        prepare_out(p)
        (p / MARKER).write_text("deltaquad reproduce writes here; --overwrite replaces it\n")
    except OutputDirError:
        raise
    except OSError as e:
        raise OutputDirError(os_error_message(p, e)) from None
    return p


def workspace_experiment(out: Path, quick: bool) -> tuple[Section, dict]:
    """Thesis 3.2 / fig. 3.3: the Delta's workspace with joint limits."""
    from deltaquad import DeltaGeometry, delta
    from deltaquad.analysis.workspace import workspace
    from deltaquad.analysis.workspace_plot import plot_workspace

    g = DeltaGeometry()
    ws = workspace(g, spacing=0.008 if quick else 0.004)
    start, end = np.array([0.0, 0.08, -0.18]), np.array([0.0, 0.0, -0.18])
    path = np.linspace(start, end, 81)
    theta = delta.inverse_kinematics(g, path)
    files = plot_workspace(ws, out / "workspace", marks={"move start": start, "move end": end})
    c = ws.cylinder
    m = {
        "workspace": {
            "reachable_volume_m3": ws.volume,
            "cylinder_radius_m": c.radius,
            "cylinder_z_min_m": c.z_min,
            "cylinder_z_max_m": c.z_max,
            "thesis_move_theta_start_deg": np.degrees(theta[0]),
            "thesis_move_theta_end_deg": np.degrees(theta[-1]),
            "thesis_move_max_passive_deg": float(np.degrees(np.abs(delta.passive_angles(g, path)).max())),
        }
    }
    rows = [{"quantity": "reachable volume [L]", "value": ws.volume * 1e3},
            {"quantity": "inscribed cylinder radius [mm]", "value": c.radius * 1e3},
            {"quantity": "cylinder z range [mm]", "value": f"{c.z_min * 1e3:.0f} .. {c.z_max * 1e3:.0f}"},
            {"quantity": "thesis move: theta at start [deg]", "value": str(np.round(np.degrees(theta[0]), 1))},
            {"quantity": "thesis move: theta at end [deg]", "value": str(np.round(np.degrees(theta[-1]), 1))}]
    text = ("Reachability of the reference Delta (assumed geometry, `DeltaGeometry()`), with the actuated limits "
            f"[{np.degrees(g.theta_min):.0f}, {np.degrees(g.theta_max):.0f}] deg and the Bezier flexures' "
            f"+-{np.degrees(g.passive_max):.0f} deg passive travel, and the largest vertical cylinder inside it. "
            "The thesis' move (80 mm lateral offset to below the centre) lies inside.")
    sec = Section("workspace", "Delta workspace (thesis 3.2)", text, [f.name for f in files],
                  [markdown_table(rows)])
    return sec, m


_THESIS_6_2 = {
    "6.11": ("go from start to end", "the arm does most of the motion"),
    "6.12": ("the same, arm motion made costly (thesis' W_A)", "the quad does nearly all of it"),
    "6.13": ("obstacle + desired final configuration", "reached, no collision, arm extended"),
    "6.14": ("impossible mission", "collision avoided, configuration task unmet"),
    "6.15": ("relaxed mission", "reached without collision"),
}


def planner_experiment(out: Path, quick: bool) -> tuple[Section, dict]:
    """Thesis 6.2 / fig. 6.11-6.15: redundancy resolution for the planar quad + 2-link arm."""
    from .planar.experiment import reproduce_6_2

    m = reproduce_6_2(out, quick=quick)
    rows = []
    for key, (mission, thesis) in _THESIS_6_2.items():
        r = m[key]
        rows.append({"figure": key, "mission": mission, "thesis": thesis, "status": r["status"],
                     "reached": r["reached"], "final error": r["final_error"],
                     "min clearance": r["min_obstacle_clearance"] if r["min_obstacle_clearance"] is not None else "-",
                     "arm travel [rad]": r["arm_joint_travel_rad"], "quad travel": r["quad_travel"],
                     "steps": r["steps"]})
    ke = m["6.12"]
    text = (
        "The planar example of thesis 6.2 (its y-z plane written x-y as in its appendix D; lengths in the "
        "thesis' units), solved with the weighted, damped redundancy resolution of eq. 5.3-5.13 "
        "(`deltaquad.plan`, derivation and the thesis' typos in `docs/planner.md`). "
        f"6.12 uses the thesis' own arm cost W_A = diag(1, 1, 501, 501): arm travel "
        f"{ke['arm_joint_travel_rad']:.3f} rad vs {m['6.11']['arm_joint_travel_rad']:.3f} rad in 6.11. "
        "**Where we differ:** with *physical* kinetic-energy weights (the moving masses' kinetic energy) the "
        "arm stays the cheaper mover, because it moves far less mass than the whole vehicle: arm travel "
        f"{ke['ke_arm_joint_travel_rad']:.3f} rad (reported as `ke_*` in metrics.json). The thesis' figure "
        "6.12 therefore reflects a large, non-physical arm weight (as its appendix listing has), not kinetic "
        "energy. Only the quad body is kept clear of the obstacle (as in the thesis); the arm may cross it.")
    figs = []
    for stem in ("fig6_11", "fig6_12", "fig6_13", "fig6_14", "fig6_15", "fig6_12_kinetic_energy"):
        figs += [f"{stem}.png", f"{stem}.svg"]
    sec = Section("planner", "Optimal trajectory generation (thesis 6.2, fig. 6.11-6.15)", text, figs,
                  [markdown_table(rows)])
    return sec, {k: m[k] for k in _THESIS_6_2}


def pick_shelf_experiment(out: Path, quick: bool) -> tuple[Section, dict]:
    """Chapter 5 in 3-D: a shelf pick planned for the quad + Delta and flown in the simulator."""
    from .shelf_pick.flight import fly_pick_shelf
    from .shelf_pick.experiment import pick_shelf

    m = pick_shelf(out, quick=quick)
    f = fly_pick_shelf(out, quick=quick)
    rows = [{"quantity": "plan: " + k, "value": m[k]} for k in (
        "status", "final_error_m", "min_clearance_m", "clearance_required_m", "no_obstacle_min_clearance_m",
        "max_theta_deg", "min_theta_deg", "max_passive_deg", "quad_travel_m", "arm_joint_travel_rad",
        "duration_s")]
    rows += [{"quantity": "flight: " + k, "value": f[k]} for k in (
        "sensors", "ee_goal_error_max_m", "ee_goal_error_rms_m", "min_clearance_m", "min_arm_clearance_m",
        "contacts", "quad_track_error_max_m", "ee_track_error_max_m")]
    text = ("The planner of chapter 5 on the real vehicle: quad + Delta, the shelf as an obstacle for the quad "
            "body (a box around the rotors plus a margin), actuated and passive-joint limits as potentials, "
            "energy weights from the real masses (the core's dynamics). Without the obstacle term the rotors would "
            f"hit the shelf (clearance {m['no_obstacle_min_clearance_m'] * 1e3:.0f} mm). The plan is retimed into a "
            "smooth 100 Hz reference and flown in the MuJoCo simulator by the flight controller (CTF, end-effector "
            f"world hold; sensors: {f['sensors']}): the end-effector holds the grasp point within "
            f"{f['ee_goal_error_max_m'] * 1e3:.2f} mm (goal: 5 mm), the rotor box stays "
            f"{f['min_clearance_m'] * 1e3:.0f} mm from the shelf, {f['contacts']} contacts. Grasping and the retreat "
            "with the payload are not part of this plan.")
    figs = [x for x in ("pick_shelf.png", "pick_shelf.svg", "pick_shelf_flight.png", "pick_shelf_flight.svg")
            if (out / x).exists()]
    return Section("pick_shelf", "Shelf pick, planned in 3-D and flown (chapter 5)", text, figs,
                   [markdown_table(rows)]), {"pick_shelf": m, "pick_shelf_flight": f}


def pick_place_experiment(out: Path, quick: bool) -> tuple[Section, dict]:
    """Beyond the thesis: the pick-and-place mission flown end to end with each arm."""
    from .pick_place.compare import pick_place_section

    return pick_place_section(out, quick)


def stabilisation_experiment(out: Path, quick: bool) -> tuple[Section, dict]:
    """Thesis 6.1 / fig. 6.2-6.10: the stabilisation runs in the full simulator (scenarios/ch6/)."""
    from .stabilisation.report import reproduce_ch6

    return reproduce_ch6(out, quick, progress=_PROGRESS)


def visual_experiment(out: Path, quick: bool) -> tuple[Section, dict]:
    """Animations of the thesis 6.5 run and of the shelf pick, with links to their 3D
    replay pages (deltaquad.viz), from the runs the sections above wrote."""
    from deltaquad.viz.media import run_media
    from .stabilisation.runs import SETTLE

    runs = [("6.5 (CTF + L1)", out / "ch6" / "6.5-ctf_l1", "anim_6_5", SETTLE, 1.0),
            ("shelf pick, flown", out / "run", "anim_pick_shelf", None, 2.0)]
    media, lines, figs = {}, [], []
    for title, run_dir, stem, start, speed in runs:
        if not (run_dir / "log" / "meta.json").is_file():
            lines.append(f"- {title}: no run in {run_dir.relative_to(out)} (its section did not fly it)")
            continue
        m = run_media(run_dir, out, stem, start=start, speed=speed, quick=quick)
        media[stem] = m
        figs.append(m["animation"])
        lines.append(f"- {title}: [3D replay]({m['replay']}) (opens from disk in a browser), animation "
                     f"`{m['animation']}` below ({m['frames']} frames at {speed:g}x, renderer {m['renderer']})")
    text = ("The runs above, to look at. Each replay page is self-contained (three.js inlined): time slider, "
            "play/pause, speed, follow camera, attitude error and reaction torque plotted in sync.\n\n"
            + "\n".join(lines))
    return Section("visual", "Animations and 3D replays", text, figs), {"visual": media}


def experiments() -> list[tuple[str, Experiment]]:
    """The experiments, in order, as (name, function)."""
    return [("workspace", workspace_experiment), ("stabilisation 6.1", stabilisation_experiment),
            ("planner 6.2", planner_experiment), ("shelf pick", pick_shelf_experiment),
            ("pick and place", pick_place_experiment), ("animations", visual_experiment)]


def reproduce(out_dir: str | Path, *, quick: bool = False, progress: bool = True, overwrite: bool = False) -> Report:
    """Run every experiment into ``out_dir`` (:func:`prepare_report_out`: empty, or an earlier
    reproduction replaced with ``overwrite``); returns the report (already written)."""
    from tqdm import tqdm

    global _PROGRESS
    # bars only on a terminal: to a file or a pipe tqdm's carriage returns and cursor-up escape
    # codes (nested bars) would litter the output; there one plain line per experiment is printed
    tty = sys.stderr.isatty()
    _PROGRESS = progress and tty
    out = prepare_report_out(out_dir, overwrite)
    rep = Report(out, "deltaquad: reproduction of Haberfeld 2017",
                 intro=("Each section reproduces part of the thesis with deltaquad's models and states where and "
                        "why the numbers differ. " + ("**Quick mode**: shortened runs." if quick else "")))
    exps = experiments()
    bar = tqdm(exps, desc="reproduce", unit="exp", disable=not (progress and tty))
    t0 = time.perf_counter()
    for name, fn in bar:
        bar.set_postfix_str(name)
        if progress and not tty:
            print(f"reproduce: {name} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
        sec, m = fn(out, quick)
        rep.add(sec, m)
    rep.metrics["_run"] = {"quick": quick, "wall_time_s": time.perf_counter() - t0}
    rep.write()
    return rep
