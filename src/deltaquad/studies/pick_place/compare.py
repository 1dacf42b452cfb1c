"""The pick-and-place mission flown with each arm (``flight.arm = delta`` and ``serial``,
the same planned reference: the Delta's platform track is the serial arm's tool track),
compared in one table, and the report's section "Beyond the thesis: pick and place"."""

from __future__ import annotations

import shutil
from pathlib import Path

from ...analysis.report import Section, markdown_table

MISSION = "missions/pick_place"
#: The metrics of the comparison table, in order.
ROWS = ("termination", "grasped", "placed", "place_error_mm", "ee_world_error_grasp_mm", "ee_world_error_place_mm",
        "max_vehicle_tracking_error_mm", "takeoff_sag_mm", "min_rotor_clearance_mm", "unplanned_contacts",
        "mission_time_s", "energy_used_J", "payload_mass_estimate_g", "failure_reason")


def fly_arms(out: Path, arms=("delta", "serial")) -> dict[str, dict]:
    """Fly the mission once per arm into ``out/pick_place_<arm>``; metrics by arm."""
    from ...run import run_file

    res = {}
    for arm in arms:
        res[arm] = run_file(MISSION, out / f"pick_place_{arm}", overrides=[f"flight.arm={arm}"], overwrite=True)
    return res


def table(res: dict[str, dict]) -> str:
    """Markdown table: one row per metric, one column per arm."""
    def cell(v):
        return f"{v:.1f}" if isinstance(v, float) else ("-" if v is None else str(v))

    rows = [{"metric": k, **{arm: cell(m.get(k)) for arm, m in res.items()}} for k in ROWS]
    return markdown_table(rows)


def pick_place_section(out: Path, quick: bool) -> tuple[Section, dict]:
    """The report's section: both arms (the Delta only in quick mode), their figures and table."""
    arms = ("delta",) if quick else ("delta", "serial")
    res = fly_arms(out, arms)
    figs = []
    for arm in arms:
        src = out / f"pick_place_{arm}" / "mission.png"
        if src.is_file():
            dst = out / f"pick_place_{arm}.png"
            shutil.copyfile(src, dst)
            figs.append(dst.name)
    d = res["delta"]
    from ...control import analysis
    from ...control.gains import with_gains
    from ...scenarios import find, read

    raw = read(find(MISSION))
    box_g = 1000 * float(raw["object"]["mass"])
    p = with_gains(None, raw["flight"]["controller"]["gains"])
    xy, z = (analysis.position_margins(p, ax, l1=True) for ax in (0, 2))
    est = d.get("payload_mass_estimate_g")
    est_text = ("no payload estimate." if est is None else
                f"the payload estimate from the servos' present load, {est:.1f} g over the carry against the box's "
                f"{box_g:.0f} g ({est - box_g:+.1f} g).")
    def mm(v):  # a figure the judge leaves None when the flight gave no samples for it
        return "n/a" if v is None else f"{v:.1f}"

    ee = [v for v in (d.get("ee_world_error_grasp_mm"), d.get("ee_world_error_place_mm")) if v is not None]
    vt = d.get("max_vehicle_tracking_error_mm")
    vt_goal = ("not measured)." if vt is None else "met)." if vt <= 20 else
               "not met; docs/missions.md, \"Tracking\", says where it comes from).")
    text = ("The job the vehicle exists for, planned and flown end to end (docs/missions.md): take-off from the "
            "floor, approach shelf A, grasp a box with an adhesion pad, lift it, carry it over a wall to shelf B, "
            "place it, release, retreat and land. The approach, the carry and the transit are planned by the "
            "Chapter 5 planner (energy weights, joint and passive-joint limits, obstacle potentials on the rotor "
            "box grown down to the arm and the box), the other legs are vertical minimum-jerk moves; the legs are "
            "stitched into one smooth reference. The box is a free body resting on the shelf by contact, its mass "
            "unknown to the controller; the mission counts as completed only when the box ends at rest on shelf B "
            f"within its tolerance. Delta: {d['termination']}, box {mm(d.get('place_error_mm'))} mm from its target, "
            f"end effector within {mm(max(ee) if ee else None)} mm "
            f"of its plan over the grasp and place windows, vehicle tracking error up to "
            f"{mm(vt)} mm (goal 20 mm: " + vt_goal
            + f" Position loops designed for tracking: x and y {xy.gain_margin_db:.1f} dB / {xy.phase_margin_deg:.0f} deg "
            f"at {xy.w_gc:.1f} rad/s, z {z.gain_margin_db:.1f} dB / {z.phase_margin_deg:.0f} deg at {z.w_gc:.1f} rad/s "
            f"(sampled loops, deltaquad.control.analysis.position_margins); " + est_text
            + ("" if "serial" in res else " **Quick mode**: the serial arm is not flown."))
    return Section("pick_place", "Beyond the thesis: pick and place", text, figs, [table(res)]), {"pick_place": res}


__all__ = ["fly_arms", "table", "pick_place_section", "ROWS", "MISSION"]
