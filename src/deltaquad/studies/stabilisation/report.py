"""The thesis 6.1 section of ``deltaquad reproduce``: fly every run of
:data:`deltaquad.studies.stabilisation.runs.RUNS`, compute the metrics, draw fig. 6.2-6.10 and the
serial-vs-parallel sensitivity figure, check the targets (docs/ch6.md)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import figures as ch6_figures
from . import metrics as ch6_metrics
from . import runs, serial_vs_parallel
from deltaquad.analysis.report import Section, markdown_table

# The targets of thesis 6.1 (docs/ch6.md), on the excited axis (roll for the base move; the thesis' "pitch").
TARGETS = (
    ("6.3", "CTF cuts the peak excited-axis error >= 3x vs the baseline", "6.3/baseline", "6.3/ctf", "peak", 3.0),
    ("6.5", "CTF+L1 peak <= 1/3 of CTF", "6.5/ctf", "6.5/ctf_l1", "peak", 3.0),
    ("6.5", "CTF+L1 rms <= 1/3 of CTF", "6.5/ctf", "6.5/ctf_l1", "rms", 3.0),
    ("6.5", "CTF+L1 peak <= 1/10 of baseline", "6.5/baseline", "6.5/ctf_l1", "peak", 10.0),
    ("6.5", "CTF+L1 rms <= 1/10 of baseline", "6.5/baseline", "6.5/ctf_l1", "rms", 10.0),
    ("6.6", "CTF+L1 peak <= 1/3 of CTF", "6.6/ctf", "6.6/ctf_l1", "peak", 3.0),
    ("6.6", "CTF+L1 rms <= 1/3 of CTF", "6.6/ctf", "6.6/ctf_l1", "rms", 3.0),
    ("6.6", "CTF+L1 peak <= 1/10 of baseline", "6.6/baseline", "6.6/ctf_l1", "peak", 10.0),
    ("6.6", "CTF+L1 rms <= 1/10 of baseline", "6.6/baseline", "6.6/ctf_l1", "rms", 10.0),
)


# The project's own targets for the controller past the thesis (not the thesis'; it states no
# such numbers): (key, metric, bound, text). Peak excited-axis error, full runs, realistic servos.
PROJECT_TARGETS = (
    ("6.3/ctf_preview", "peak_excited_axis_error_deg", 0.1, "peak <= 0.1 deg"),
    ("6.5/ctf_l1_preview", "peak_excited_axis_error_deg", 0.05, "peak <= 0.05 deg"),
    ("6.6/ctf_l1_preview", "peak_excited_axis_error_deg", 0.1, "peak <= 0.1 deg (sensor noise)"),
    ("6.5/ctf_l1_preview", "max_ee_world_error_mm", 2.0, "end-effector world error <= 2 mm"),
    ("6.5/ctf_l1_preview", "max_position_drift_mm", 3.0, "position drift <= 3 mm"),
)
# What the thesis' text states for each figure, beside what we measure (docs/ch6.md).
THESIS_STATES = (
    ("6.3", "CTF without payload: 'satisfactory performance' (no number)", "6.3/ctf"),
    ("6.4", "a payload 'increases the model uncertainty dramatically', performance degrades (no number)", "6.4/ctf"),
    ("6.5", "L1 'necessary to account for model uncertainties' (no number)", "6.5/ctf_l1"),
    ("6.6", "the same with sensor noise (no number)", "6.6/ctf_l1"),
    ("6.7", "tau_m: parallel 0 -> -5 mN m, serial 0 -> -30 mN m", "6.7/parallel"),
    ("6.8", "pitch: parallel jumps to 0.005 deg, serial to 0.03 deg", "6.7/parallel"),
    ("6.10", "multi-axis, all controllers, noise: stabilised (no number)", "6.9/ctf_l1"),
)


def project_targets(metrics: dict) -> list[dict]:
    """The project's targets for the new controller, measured, with the oracle beside them."""
    orc = metrics.get("6.5/oracle", {})
    orp = metrics.get("6.5/oracle_preview", {})
    rows = []
    for key, k, bound, text in PROJECT_TARGETS:
        v = metrics[key][k]
        rows.append({"run": key, "target (project's)": text, "measured": v, "holds": bool(v <= bound),
                     "oracle (6.5)": orc.get(k, math.nan), "oracle, servo lead (6.5)": orp.get(k, math.nan)})
    return rows


def thesis_vs_measured(metrics: dict) -> list[dict]:
    rows = []
    for fig, said, key in THESIS_STATES:
        m = metrics[key]
        meas = (f"tau_m change {m['peak_tau_m_change_mNm']:.1f} mN m (serial "
                f"{metrics['6.7/serial'].get('peak_tau_m_change_mNm', math.nan):.1f})" if fig == "6.7" else
                f"peak {m['peak_excited_axis_error_deg']:.3g} deg (serial "
                f"{metrics['6.7/serial'].get('peak_excited_axis_error_deg', math.nan):.3g}); ideal servos "
                f"{metrics['6.7/parallel_ideal']['peak_excited_axis_error_deg']:.3g} / "
                f"{metrics['6.7/serial_ideal'].get('peak_excited_axis_error_deg', math.nan):.3g} deg" if fig == "6.8" else
                f"peak {m['peak_excited_axis_error_deg']:.3g} deg, rms {m['rms_excited_axis_error_deg']:.3g} deg")
        rows.append({"figure": fig, "thesis states": said, "we measure": meas, "run": key})
    return rows


def targets(metrics: dict) -> list[dict]:
    """Each target with the measured ratio (reference / improved) and whether it holds, on the
    error after the move starts (t_exp >= 2 s, from a settled hover; docs/ch6.md)."""
    rows = []
    for fig, text, ref, new, kind, need in TARGETS:
        k = f"{kind}_excited_axis_error_deg"
        a, b = metrics[ref][k], metrics[new][k]
        ratio = a / b if b > 0 else math.inf
        rows.append({"figure": fig, "target": text, "reference [deg]": a, "improved [deg]": b, "ratio": ratio,
                     "needed": need, "holds": bool(ratio >= need)})
    return rows


def _advantages() -> dict:
    """Where the Delta's advantages lie, in numbers (same path, model)."""
    from deltaquad import DeltaInertia, serial

    d = DeltaInertia(payload_mass=0.025)
    arm, _ = serial_vs_parallel.serial_design("compact")
    moving_delta = 3 * (d.upper_arm_mass + d.lower_link_mass) + d.platform_mass + d.payload_mass
    moving_serial = arm.link_mass[1] + arm.link_mass[2] + arm.payload_mass  # link 1 only yaws
    t, p, v, a = serial_vs_parallel._path(runs.MOVE_DURATION)
    q = serial.inverse_kinematics(arm, p, yaw_hint=math.pi / 2)
    tool_pitch = np.degrees(q[:, 1] + q[:, 2])
    from deltaquad import DeltaGeometry, delta

    tau_d = delta.base_reaction(DeltaGeometry(), d, p, v, a).tau
    tau_s = serial.base_reaction(arm, p, v, a, yaw_hint=math.pi / 2).tau
    return {"peak_servo_torque_delta_Nm": float(np.abs(tau_d).max()),
            "peak_servo_torque_serial_Nm": float(np.abs(tau_s).max()),"moving_mass_delta_kg": moving_delta, "moving_mass_serial_kg": moving_serial,
            "actuators_moving_delta": 0, "actuators_moving_serial": 1,
            "tool_orientation_change_delta_deg": 0.0,
            "tool_orientation_change_serial_deg": float(tool_pitch.max() - tool_pitch.min())}


def _armature_diagnostic(out: Path, quick: bool, key: str) -> dict:
    """Run ``key`` flown again without the servos' reflected rotor inertia
    (``--set servo.armature=0``, the plant before it had it): how the missing inertia made the
    servo loop ring and the L1 limit-cycle (docs/ch6.md)."""
    from deltaquad.sim.runner import run_scenario

    run = runs.RUN_BY_KEY[key]
    d = out / "ch6" / f"diag-{run.figure}-{run.variant}-no_armature"
    run_scenario(runs.scenario(run, quick, ("servo.armature=0.0",)), d, overwrite=True)  # the report's run dir
    return dict(ch6_metrics.run_metrics(run, d), override="servo.armature=0.0")


DIAGNOSTIC_KEYS = ("6.3/ctf", "6.5/ctf_l1", "6.9/ctf_l1")


def diag_key(key: str) -> str:
    """metrics.json key of a run's no-armature diagnostic ("6.5/ctf_l1/diagnostic_no_armature")."""
    return f"{key}/diagnostic_no_armature"


_METRIC_COLS = ("peak_excited_axis_error_deg", "rms_excited_axis_error_deg",
                "peak_excited_axis_tracking_error_deg", "peak_excited_axis_command_deg",
                "peak_pitch_error_deg",
                "peak_roll_error_deg", "pre_move_peak_excited_axis_error_deg", "peak_tau_m_mNm",
                "peak_tau_m_change_mNm", "peak_tau_m_rate_mNm_per_s", "max_position_drift_mm",
                "max_ee_world_error_mm", "energy_used_J")


def reproduce_ch6(out: Path, quick: bool, progress: bool = False) -> tuple[Section, dict]:
    """Fly thesis 6.1, write its figures into ``out``; returns the report section and metrics."""
    out = Path(out)
    runs_dir = out / "ch6"
    metrics, series = {}, {}
    it = runs.RUNS
    if progress:
        from tqdm import tqdm

        it = tqdm(runs.RUNS, desc="thesis 6.1 runs", unit="run", leave=False)
    for run in it:
        d = runs_dir / f"{run.figure}-{run.variant}"
        m = runs.fly_run(run, d, quick=quick)
        metrics[run.key] = dict(ch6_metrics.run_metrics(run, d), flown=True, termination=m["termination"],
                                scenario=str(run.file.relative_to(runs.SCENARIO_DIR.parent.parent)))
        series[run.key] = ch6_metrics.series(run, d)

    # the oracle: the true reaction of the 6.5/ctf_l1 run, fed ahead as the feedforward
    from . import oracle

    first = runs.RUN_BY_KEY["6.5/ctf_l1"]
    d = runs_dir / "6.5-oracle"
    om = oracle.fly_oracle(first, runs_dir / "6.5-ctf_l1", d, quick=quick)
    metrics["6.5/oracle"] = dict(ch6_metrics.run_metrics(first, d), flown=True, termination=om["termination"],
                                 first_run="6.5/ctf_l1", lead_s=oracle.ORACLE_LEAD,
                                 scenario="6.5/ctf_l1 with the CTF off and its truth reaction as trajectory.feedforward torque_B")
    series["6.5/oracle"] = ch6_metrics.series(first, d)
    # the same from the new controller's run, its servo lead kept (preview on, the CTF off): the
    # oracle of an arm that moves as the new controller moves it
    newr = runs.RUN_BY_KEY["6.5/ctf_l1_preview"]
    d = runs_dir / "6.5-oracle_preview"
    om = oracle.fly_oracle(newr, runs_dir / "6.5-ctf_l1_preview", d, quick=quick)
    metrics["6.5/oracle_preview"] = dict(ch6_metrics.run_metrics(newr, d), flown=True,
                                         termination=om["termination"], first_run="6.5/ctf_l1_preview",
                                         lead_s=oracle.ORACLE_LEAD,
                                         scenario="6.5/ctf_l1_preview with the CTF off (the servo lead kept) and "
                                                  "its truth reaction as trajectory.feedforward torque_B")
    series["6.5/oracle_preview"] = ch6_metrics.series(newr, d)
    # the thesis' 0.005 deg approached one of its assumptions at a time (assumptions.py)
    from . import assumptions

    metrics["6.5/assumptions"] = assumptions.fly_ladder(runs_dir, quick=quick)

    figs = []
    figs += ch6_figures.fig_6_2(out, series.get("6.5/ctf_l1"))
    for f in ("6.3", "6.4", "6.5", "6.6"):
        figs += ch6_figures.fig_attitude(out, f, {r.variant: series[r.key] for r in runs.RUNS
                                                  if r.figure == f and r.key in series and not r.ideal})
    figs += ch6_figures.fig_comparison(out, {k.split("/")[1]: series[k] for k in (
        "6.5/baseline", "6.5/ctf", "6.5/ctf_l1", "6.5/ctf_l1_preview", "6.5/oracle", "6.5/oracle_preview",
        "6.5/ctf_l1_ideal")
        if k in series})
    fp = serial_vs_parallel.fair_pair()
    figs += ch6_figures.fig_6_7(out, series["6.7/parallel"], series["6.7/serial"], fp)
    figs += ch6_figures.fig_attitude(out, "6.8", {k.split("/")[1]: series[k] for k in ("6.7/parallel", "6.7/serial")})
    figs += ch6_figures.fig_6_2(out, series.get("6.9/ctf_l1"), path="multi", stem="fig6_9", figure="6.9")
    figs += ch6_figures.fig_attitude(out, "6.10", {"ctf_l1": series["6.9/ctf_l1"]})

    sens = serial_vs_parallel.sensitivity()
    figs += ch6_figures.fig_sensitivity(out, sens)
    metrics["6.7/sensitivity"] = sens
    adv = _advantages()
    metrics["6.7/delta_advantages"] = adv
    drows = []
    for k in DIAGNOSTIC_KEYS:
        dg = metrics[diag_key(k)] = _armature_diagnostic(out, quick, k)
        drows.append({"run": k, "peak error, armature on (default) [deg]": metrics[k]["peak_excited_axis_error_deg"],
                      "peak error, no armature [deg]": dg["peak_excited_axis_error_deg"],
                      "peak tau_m raw, armature on [mN m]": metrics[k]["peak_tau_m_raw_mNm"],
                      "peak tau_m raw, no armature [mN m]": dg["peak_tau_m_raw_mNm"]})
    tg = targets(metrics)
    metrics["ch6/targets"] = tg
    ptg = project_targets(metrics)
    metrics["ch6/project_targets"] = ptg
    tvm = thesis_vs_measured(metrics)
    beyond = [{"run": k, "peak excited [deg]": metrics[k]["peak_excited_axis_error_deg"],
               "rms excited [deg]": metrics[k]["rms_excited_axis_error_deg"],
               "max EE world error [mm]": metrics[k]["max_ee_world_error_mm"],
               "max drift [mm]": metrics[k]["max_position_drift_mm"],
               "peak / oracle's": metrics[k]["peak_excited_axis_error_deg"]
               / metrics["6.5/oracle"]["peak_excited_axis_error_deg"]}
              for k in ("6.5/baseline", "6.5/ctf", "6.5/ctf_l1", "6.5/ctf_l1_preview", "6.5/oracle", "6.5/oracle_preview",
                        "6.5/ctf_l1_ideal", "6.3/ctf", "6.3/ctf_preview", "6.6/ctf_l1", "6.6/ctf_l1_preview",
                        "6.9/ctf_l1", "6.9/ctf_l1_preview", "6.7/parallel_ideal", "6.7/serial_ideal")
              if k in metrics and metrics[k].get("flown")]

    text = _text(metrics, tg, sens, adv, quick)
    mrows = [{"run": k, **{c: "n/a" if metrics[k].get(c) is None else metrics[k][c] for c in _METRIC_COLS}}
             for k in [r.key for r in runs.RUNS] + ["6.5/oracle", "6.5/oracle_preview"]]
    srows = [r for r in sens if r["design"] in ("compact", "compact+elbow_at_base", "long_low")
             and r["move_duration_s"] in (0.5, 1.0)]
    tables = ["**What the thesis states, figure by figure, and what we measure** (the thesis gives numbers only "
              "for fig. 6.7/6.8):\n\n" + markdown_table(tvm),
              "**Metrics per run** (excited axis = our roll; see docs/ch6.md for every definition). Reused runs: "
              "6.5/baseline and 6.5/ctf are the scenarios of 6.4 (same numbers), 6.7/parallel is 6.5/ctf_l1:\n\n" +
              markdown_table(mrows),
              "**Past the thesis: the servo-aware, previewed feedforward against the oracle** (the oracle: the "
              "true reaction of 6.5/ctf_l1's log fed ahead by the rotor lag, the limit of feedforward with these "
              "rotors):\n\n" + markdown_table(beyond),
              "**The thesis' 0.005 deg, one assumption at a time** (6.5/ctf_l1_ideal, each row the one above with "
              "one more of what the thesis' simulation leaves out taken away; the CTF residual is the truth's "
              "reaction minus the CTF's torque, low-passed at 20 Hz, over the move):\n\n" +
              markdown_table(metrics["6.5/assumptions"], ["assumption", "peak_excited_axis_error_deg",
                                                         "peak_over_thesis", "peak_excited_axis_command_deg",
                                                         "max_position_drift_mm", "ctf_residual_rms_mNm",
                                                         "ctf_residual_relative"]),
              "**The project's own targets for the new controller** (the thesis states none of these):\n\n" +
              markdown_table(ptg),
              "**Targets** (on the excited axis):\n\n" + markdown_table(tg),
              "**Diagnostic: the same runs without the servos' reflected rotor inertia** (`servo.armature = 0`, "
              "the servo joints with no rotor inertia):\n\n" + markdown_table(drows),
              "**Parallel vs serial, sensitivity** (a subset; all 84 rows in metrics.json `6.7/sensitivity`):\n\n" +
              markdown_table(srows, ["design", "move_duration_s", "torque_definition", "parallel_change_mNm",
                                     "serial_change_mNm", "ratio_peak_torque_change", "ratio_peak_total_torque",
                                     "ratio_peak_dynamic_torque", "ratio_peak_torque_rate",
                                     "ratio_peak_pitch_error"])]
    sec = Section("ch6_1", "Stabilising controller (thesis 6.1, fig. 6.2-6.10)", text, figs, tables)
    return sec, metrics


def _text(m: dict, tg: list[dict], sens: list[dict], adv: dict, quick: bool) -> str:
    def row(design, T, d):
        return next(r for r in sens if r["design"] == design and r["move_duration_s"] == T
                    and r["torque_definition"] == d)

    fair = row("compact", 0.5, "total")
    mixed = row("compact", 1.0, "mixed")
    held = sum(r["holds"] for r in tg)
    par = m["6.7/parallel"]
    d5, d9, d3 = (m[diag_key(k)] for k in ("6.5/ctf_l1", "6.9/ctf_l1", "6.3/ctf"))
    pre = {r.key: (r.noise, m[r.key].get("pre_move_peak_excited_axis_error_deg")) for r in runs.RUNS}
    pre_clean = max((v for n, v in pre.values() if not n and v is not None), default=math.nan)
    pre_noisy = max((v for n, v in pre.values() if n and v is not None), default=math.nan)
    return "\n\n".join([
        "Every run is a scenario file `scenarios/ch6/<figure>-<variant>.toml` (runnable alone with `deltaquad run`). "
        f"Every run first hovers {runs.SETTLE:g} s (sim time) with the arm at its start pose, so that every "
        "integrator has converged (a trimmed hover, as in the thesis' figures); then the experiment's clock starts: "
        "all times, figures and metrics are in experiment time t = t_sim - "
        f"{runs.SETTLE:g} s over [0, duration]. "
        f"Base move: hover at 1 m; at t = {runs.MOVE_T0:g} s (experiment time) the platform moves from 80 mm lateral offset (+y of the "
        f"Delta base D, parallel to body B) to below the centre of mass, minimum jerk over {runs.MOVE_DURATION:g} s. "
        "Payload unknown to the controller; no wind; sensor noise only in 6.6 and 6.9. The controller is the core "
        "FlightController in the simulator's C++ loop (`controller.kind` = baseline | ctf | ctf_l1). "
        + (f"**Quick mode**: experiments of {runs.QUICK_DURATION:g} s. " if quick else f"Experiments of {runs.DURATION:g} s. ")
        + f"Metrics over t >= {runs.MOVE_T0:g} s; from a settled hover all of that error is the move's.",
        "**Axis.** In our frames (B: x forward, y left, z up) the +y move torques the airframe about body x: that "
        "is our **roll**; the thesis calls the same axis *pitch* in its frame. The figures show roll and pitch under "
        "their real names; `peak_pitch_error_deg` etc. keep their true meaning (about body y, ~0 here for the base "
        "move), `*_excited_axis_*` is the axis the move excites and is what the targets use.",
        f"**Targets:** {held} of {len(tg)} hold (table). "
        "**Model fix this needed:** the plant's servo joints had no reflected rotor inertia (the gearbox's "
        "J_rotor N^2, ~3e-3 kg m^2 for the RX-24F, now `servo.armature`). Without it the servo loop rang at "
        "~480 Hz (the truth tau_m carried +-65 mN m of it at hover) and the L1 (omega_c = 100 rad/s) limit-cycled "
        "(~170 Hz, +-70 mN m) whenever the arm held a load off-centre: "
        f"6.5 CTF+L1 peak {d5['peak_excited_axis_error_deg']:.2f} deg without vs "
        f"{m['6.5/ctf_l1']['peak_excited_axis_error_deg']:.2f} deg with it, 6.9 "
        f"{d9['peak_excited_axis_error_deg']:.2f} vs {m['6.9/ctf_l1']['peak_excited_axis_error_deg']:.2f} deg "
        "(diagnostic table; `<run>/diagnostic_no_armature` in metrics.json).",
        "**Where we still differ from the thesis** (its figures show hundredths of a degree, ours tenths): "
        "(1) the plant's RX-24F compliance loop tracks the smooth command with ~25 ms lag and a bus-rate (100 Hz) "
        "staircase, so the true tau_m is jerkier than the CTF's smooth servo prediction; with no payload (6.3) CTF "
        f"leaves {m['6.3/ctf']['peak_excited_axis_error_deg']:.2f} deg of roll (no-armature: "
        f"{d3['peak_excited_axis_error_deg']:.2f}); the thesis' servo was evidently ideal. (2) Start transient: "
        f"removed by the {runs.SETTLE:g} s settle hover (5 time constants of the slowest mode, the baseline's "
        "attitude integrator at -0.33 1/s, docs/control.md); the hover before the move is settled (column "
        "pre_move_peak..., at most "
        f"{pre_clean:.3f} deg without noise, {pre_noisy:.2f} deg with; "
        "it was up to 8 deg without the settle), so the error after 2 s is the move's alone. The baseline's large "
        "error is real: the move removes the 80 mm offset's static torque in 0.5 s and its trimmed integrator "
        "unwinds over seconds. "
        "(3) Errors are against level; the position loop's own tilt commands (column peak_excited_axis_command) "
        "count as error, the tracking column is against the commanded attitude. (4) tau_m is "
        f"{par['tau_m_source']}, low-passed at 50 Hz.",
        f"**Parallel vs serial (fig. 6.7/6.8).** Serial run: flown. {_flown_pair(m)} Model, fair pair (same "
        "three RX-24F, same path, compact serial arm with its elbow servo on the arm, total torque, "
        f"{fair['move_duration_s']:g} s move): serial/parallel peak torque change {fair['ratio_peak_torque_change']:.2f}x, "
        f"peak dynamic torque {fair['ratio_peak_dynamic_torque']:.2f}x, peak torque rate "
        f"{fair['ratio_peak_torque_rate']:.2f}x, peak attitude error (linear loop model) "
        f"{fair['ratio_peak_pitch_error']:.2f}x - not the thesis' ~6x. "
        "The thesis' ratio appears only with a mismatched torque definition: the Delta's *dynamic* part (weight "
        "excluded) against the serial arm's *total* reaction, on a slow move: "
        f"{mixed['ratio_peak_torque_change']:.1f}x at 1 s ({mixed['parallel_change_mNm']:.1f} vs "
        f"{mixed['serial_change_mNm']:.1f} mN m; thesis 5 vs 30 mN m). Long, low-hung serial arms reach 2-5x on "
        "total torque; moving the elbow servo to the base makes the serial arm as good as or better than the Delta "
        "(ratios < 1). Figure `fig6_7_sensitivity`.",
        "**Where the Delta's advantages lie** (same path): the platform keeps its orientation (tool orientation "
        f"change 0 deg vs {adv['tool_orientation_change_serial_deg']:.0f} deg for the 3-DoF serial arm, which cannot "
        "hold it without a 4th joint); no actuator rides on the arm (0 vs 1 servo moving; moving mass "
        f"{adv['moving_mass_delta_kg'] * 1e3:.0f} g vs {adv['moving_mass_serial_kg'] * 1e3:.0f} g); the third DoF "
        "(z) comes without a wrist (fig. 6.9/6.10 fly all three); the three servos share the load: peak servo "
        f"torque along the move {adv['peak_servo_torque_delta_Nm']:.3f} N m vs "
        f"{adv['peak_servo_torque_serial_Nm']:.3f} N m on the serial shoulder "
        f"({adv['peak_servo_torque_serial_Nm'] / adv['peak_servo_torque_delta_Nm']:.1f}x), i.e. more torque headroom "
        "(bandwidth) per servo for the same move.",
        _beyond_text(m),
    ])


def _beyond_text(m: dict) -> str:
    """The controller past the thesis, the oracle, the ideal servos, the baseline's drift."""
    pk = "peak_excited_axis_error_deg"
    o, n5, t5 = m["6.5/oracle"], m["6.5/ctf_l1_preview"], m["6.5/ctf_l1"]
    op = m["6.5/oracle_preview"]
    i5, ip, isr = m["6.5/ctf_l1_ideal"], m["6.7/parallel_ideal"], m["6.7/serial_ideal"]
    return (
        "**Past the thesis: servo-aware, previewed feedforward** (keys `*_preview`, docs/control.md): the CTF's "
        "servo model identified on the RX-24F model and corrected by the present positions read over the bus, the arm "
        "reference previewed (feedforward 30 ms ahead for the rotor lag, servo goal 25 ms ahead for the servo lag), "
        "the payload estimated and fed into the model. 6.5: peak "
        f"{n5[pk]:.3f} deg against the thesis controller's {t5[pk]:.3f} deg ({t5[pk] / n5[pk]:.1f}x), end-effector "
        f"world error {n5['max_ee_world_error_mm']:.1f} mm (was {t5['max_ee_world_error_mm']:.1f}), drift "
        f"{n5['max_position_drift_mm']:.1f} mm (was {t5['max_position_drift_mm']:.1f}). 6.3: "
        f"{m['6.3/ctf_preview'][pk]:.3f} deg (CTF {m['6.3/ctf'][pk]:.2f}, baseline {m['6.3/baseline'][pk]:.2f}: "
        f"{m['6.3/baseline'][pk] / m['6.3/ctf_preview'][pk]:.0f}x). "
        f"**The oracle** (the true reaction of 6.5/ctf_l1's log, low-passed at 20 Hz, fed {o['lead_s'] * 1e3:.0f} ms "
        "ahead as the feedforward with the CTF off; the best any feedforward can do with these rotors and servos): "
        f"peak {o[pk]:.3f} deg, end-effector {o['max_ee_world_error_mm']:.1f} mm, drift "
        f"{o['max_position_drift_mm']:.1f} mm; from the new controller's own run, its servo lead kept "
        f"(`6.5/oracle_preview`): peak {op[pk]:.3f} deg, end-effector {op['max_ee_world_error_mm']:.1f} mm, drift "
        f"{op['max_position_drift_mm']:.1f} mm. The new controller is at {n5[pk] / o[pk]:.2f}x the first oracle's "
        f"peak and {n5[pk] / op[pk]:.2f}x the second's. "
        "The project's targets (0.05 deg for 6.5, 2 mm, 3 mm; the thesis states none of them) are below what the "
        "oracle reaches: the RX-24F model's compliance loop does not move the arm the same way twice (a run and its "
        "repetition with a different attitude history differ by up to 7 mN m of reaction torque during the move), "
        "so no feedforward, even one from the truth, cancels it; what remains is left to the feedback loop, whose "
        "bandwidth the 35 ms rotor lag bounds. The end-effector error is the servo's tracking error during the "
        "move plus the body's drift. "
        f"**Ideal servos** (`[servo] ideal = true`, the thesis' assumption): the thesis' CTF+L1 flies 6.5 at "
        f"{i5[pk]:.3f} deg; 6.7/6.8 parallel {ip[pk]:.3f} deg, serial {isr.get(pk, math.nan):.3f} deg against the "
        "thesis' 0.005 / 0.03 deg. Even with ideal servos the thesis' level is not reached, so the remaining gap is "
        "the controller's (rotor lag, payload), not only the servo's. "
        "**The baseline's 0.5-0.7 m drift after the move**: the move takes away the 80 mm offset's static torque in "
        "0.5 s; the baseline's attitude integrator, trimmed for it, unwinds over seconds (its -0.33 1/s mode), so "
        "the airframe stays tilted by several degrees for seconds; each degree of tilt is 0.17 m/s^2 of horizontal "
        "acceleration, and the position loop (kp 1 1/s) lets the vehicle run 0.5-0.7 m before it brings it back. "
        "The CTF removes most of the torque step and with it most of the drift; the rest (8 mm with CTF+L1) is the "
        "arm's momentum: moving 0.13 kg by 80 mm shifts the vehicle by ~10 mm unless the rotors push.")


def _flown_pair(m: dict) -> str:
    par, ser = m["6.7/parallel"], m["6.7/serial"]
    r = ser["peak_excited_axis_error_deg"] / par["peak_excited_axis_error_deg"]
    return ("Flown with all controllers on: peak excited-axis (roll) error serial "
            f"{ser['peak_excited_axis_error_deg']:.2f} deg vs parallel {par['peak_excited_axis_error_deg']:.2f} deg "
            f"(serial/parallel {r:.2f}x; thesis 0.03 vs 0.005 deg, 6x), peak tau_m change "
            f"{ser['peak_tau_m_change_mNm']:.0f} vs {par['peak_tau_m_change_mNm']:.0f} mN m (truth), peak tau_m rate "
            f"{ser['peak_tau_m_rate_mNm_per_s']:.0f} vs {par['peak_tau_m_rate_mNm_per_s']:.0f} mN m/s.")


__all__ = ["reproduce_ch6", "targets", "TARGETS"]
