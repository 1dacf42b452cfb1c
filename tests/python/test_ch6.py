"""Thesis 6.1 (fig. 6.2-6.10) on the quick runs: scenario files, metrics, targets, the
parallel-vs-serial sensitivity study. Targets the simulator does not meet are asserted
as measured (docs/ch6.md says why), never loosened."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from deltaquad.sim.reference import setpoint_table
from deltaquad.sim.scenario import load_scenario
from deltaquad.studies.stabilisation import metrics as ch6_metrics
from deltaquad.studies.stabilisation import runs as ch6
from deltaquad.studies.stabilisation import serial_vs_parallel as ch6_serial

KEYS = ["6.3/baseline", "6.3/ctf", "6.4/baseline", "6.4/ctf", "6.5/baseline", "6.5/ctf", "6.5/ctf_l1",
        "6.6/baseline", "6.6/ctf", "6.6/ctf_l1", "6.7/parallel", "6.7/serial", "6.9/ctf_l1",
        "6.3/ctf_preview", "6.5/ctf_l1_preview", "6.6/ctf_l1_preview", "6.9/ctf_l1_preview",
        "6.5/ctf_l1_ideal", "6.7/parallel_ideal", "6.7/serial_ideal"]
FIELDS = ["peak_pitch_error_deg", "rms_pitch_error_deg", "peak_roll_error_deg", "rms_roll_error_deg",
          "peak_tau_m_mNm", "peak_tau_m_rate_mNm_per_s", "max_position_drift_mm", "max_ee_world_error_mm",
          "energy_used_J", "peak_excited_axis_error_deg"]


BEFORE = json.loads((Path(__file__).parent.parent / "data" / "ch6_setpoints_before.json").read_text())


def test_scenario_files_are_short_and_say_what_the_runs_are():
    assert [r.key for r in ch6.RUNS] == KEYS
    for r in ch6.RUNS:
        assert len(r.file.read_text().splitlines()) < 80, r.file
        s = load_scenario(r.file)
        sw = s.controller.switches()
        assert sw["enable_ctf"] == r.ctf and sw["enable_l1"] == r.l1 and s.controller.kind == r.kind
        assert s.payload.mass == r.payload and s.sensors.perfect == (not r.noise) and s.arm == r.arm


THESIS_RUNS = [r for r in ch6.RUNS if r.file.stem in BEFORE]   # the 13 runs of thesis 6.1


def test_the_runs_past_the_thesis_fly_their_thesis_runs_setpoints():
    """The preview and ideal-servo runs are their thesis run plus switches: the same setpoints."""
    assert len(THESIS_RUNS) == 13
    for r in ch6.RUNS:
        if r in THESIS_RUNS:
            continue
        s = load_scenario(r.file)
        base = load_scenario(ch6.SCENARIO_DIR / f"{r.figure}-{r.variant.rsplit('_', 1)[0]}.toml")
        a = setpoint_table(s.trajectory, s.arm, 0.01, s.duration)
        b = setpoint_table(base.trajectory, base.arm, 0.01, base.duration)
        assert a.shape == b.shape and np.array_equal(a, b), r.key
        assert s.servo.ideal == r.ideal and all(getattr(s.controller, k) for k in r.switches), r.key
        assert not base.servo.ideal and not base.controller.preview


@pytest.mark.parametrize("run", THESIS_RUNS, ids=lambda r: r.key)
def test_runs_fly_the_same_setpoints_as_before(run):
    """Every field and the setpoint stream of each run against the waypoint files the runs
    were flown from before they were written in segments (tests/data: their waypoints, 6
    significant digits, interpolated linearly by the plant), on a 1 ms grid of sim time."""
    old = BEFORE[run.file.stem]
    s = load_scenario(run.file)
    assert (s.name, s.seed, s.arm, s.payload.mass, s.sensors.perfect) == (
        old["name"], old["seed"], old["arm"], old["payload_mass"], old["sensors_perfect"])
    assert s.sim_duration == pytest.approx(old["duration"])
    assert s.controller.kind == old["controller"]["kind"] and s.controller.impl == old["controller"]["impl"]
    assert s.controller.ctf_model == old["controller"]["ctf_model"]
    assert list(s.initial.position) == old["initial_position"] and list(s.wind.mean) == old["wind"]["mean"]
    wo = np.array(old["waypoints"])
    new = setpoint_table(s.trajectory, s.arm, 1.0 / s.radio.rate_hz, s.duration)
    t = np.arange(0.0, old["duration"] + 1e-9, 1e-3)
    for cols_old, cols_new in (((1, 2, 3), (1, 2, 3)), ((4,), (7,)), ((5, 6, 7), (8, 9, 10))):
        for co, cn in zip(cols_old, cols_new):
            a, b = np.interp(t, wo[:, 0], wo[:, co]), np.interp(t, new[:, 0], new[:, cn])
            tol = 5e-6 * np.abs(wo[:, co]).max() + 1e-12  # the old files' 6 significant digits
            assert np.abs(a - b).max() <= tol, (run.key, co, np.abs(a - b).max())
    assert np.all(new[:, 4:7] == 0.0) and np.all(new[:, 11:14] == 0.0)  # the vehicle holds its point


def test_scenarios_settle_before_the_experiment():
    """Sim time = SETTLE + experiment time: hover with the arm at its start pose, then the move."""
    for r in ch6.RUNS:
        s = load_scenario(r.file)
        assert s.settle == ch6.SETTLE == 15.0 and s.duration == ch6.DURATION == 6.0
        assert s.trajectory.arm.segments[0].t0 == ch6.MOVE_T0 == 2.0
        tab = setpoint_table(s.trajectory, s.arm, 0.01, s.duration)
        hold = tab[:, 0] <= ch6.SETTLE + ch6.MOVE_T0 + 1e-9
        assert np.ptp(tab[hold, 8:11], axis=0).max() == 0.0  # the arm at its start pose until the move


def test_the_thesis_move_is_the_closed_form_min_jerk():
    T = ch6.MOVE_DURATION
    t = np.linspace(0, T, 2001)
    p, v, a = ch6.platform_reference("base", t + ch6.MOVE_T0)
    d = ch6.MOVE_END[1] - ch6.MOVE_START[1]
    assert p[0, 1] == pytest.approx(0.08) and p[-1, 1] == pytest.approx(0.0, abs=1e-12)
    assert np.abs(v[:, 1]).max() == pytest.approx(1.875 * abs(d) / T, rel=1e-5)
    assert np.abs(a[:, 1]).max() == pytest.approx(10 / math.sqrt(3) * abs(d) / T**2, rel=1e-3)
    assert np.allclose(np.gradient(p[:, 1], t), v[:, 1], atol=2e-3)


def test_tau_rate_filter_on_a_ramp():
    dt = 1e-3
    t = np.arange(0, 2, dt)
    x = np.column_stack([0.05 * t, np.zeros_like(t)])
    r = ch6_metrics.torque_rate(x, dt)
    assert np.allclose(r[200:-200, 0], 0.05, rtol=1e-6)


def test_linear_loop_rejects_a_step_torque():
    t = np.arange(0, 30, 1e-3)
    y = ch6_serial.attitude_response(t, np.full_like(t, 0.0196))
    assert abs(y[-1]) < 1e-3 * np.abs(y).max()  # integral action: zero steady-state error
    assert 0.5 < math.degrees(np.abs(y).max()) < 20


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    from deltaquad.studies.stabilisation.report import reproduce_ch6

    out = tmp_path_factory.mktemp("ch6")
    sec, m = reproduce_ch6(out, quick=True)
    json.dumps(m)  # serialisable
    return out, sec, m


def test_every_run_has_the_ch6_metrics(quick):
    out, sec, m = quick
    for k in KEYS:
        assert all(f in m[k] for f in FIELDS), k
    for k in KEYS:
        assert m[k]["flown"] is True, k  # the serial arm too
        assert m[k]["termination"] == "completed", k
        assert m[k]["tau_m_source"] == "truth (logged tau_m)", k
    for f in ("fig6_2", "fig6_3", "fig6_4", "fig6_5", "fig6_6", "fig6_7", "fig6_8", "fig6_9", "fig6_10",
              "fig6_7_sensitivity", "fig6_5_comparison"):
        assert (out / f"{f}.png").exists() and (out / f"{f}.svg").exists()


def test_hover_is_settled_when_the_move_starts(quick):
    """The settle phase: no start transient left at t_exp = 1.5-2 s (was up to 8 deg)."""
    _, _, m = quick
    for r in ch6.RUNS:
        lim = 0.2 if r.noise else 0.02
        assert m[r.key]["pre_move_peak_excited_axis_error_deg"] < lim, r.key
        assert m[r.key]["window_s"][0] == ch6.MOVE_T0


def test_base_move_excites_roll_not_pitch(quick):
    _, _, m = quick
    for k in ("6.3/baseline", "6.5/ctf", "6.7/parallel"):
        assert m[k]["excited_axis"] == "roll"
        assert m[k]["peak_pitch_error_deg"] < 1e-3 * m[k]["peak_roll_error_deg"]


def test_target_6_3_ctf_beats_baseline_3x(quick):
    _, _, m = quick
    r = m["6.3/baseline"]["peak_excited_axis_error_deg"] / m["6.3/ctf"]["peak_excited_axis_error_deg"]
    assert r >= 3.0


def test_targets_6_5_6_6_l1(quick):
    """With the unknown 25 g payload, CTF+L1 peak and RMS excited-axis error <= 1/3 of CTF
    alone and <= 1/10 of the baseline, without and with sensor noise."""
    _, _, m = quick
    for fig in ("6.5", "6.6"):
        b, c, l1 = (m[f"{fig}/{v}"] for v in ("baseline", "ctf", "ctf_l1"))
        for kind in ("peak", "rms"):
            k = f"{kind}_excited_axis_error_deg"
            assert l1[k] <= c[k] / 3, (fig, kind)
            assert l1[k] <= b[k] / 10, (fig, kind)
    assert all(t["holds"] for t in m["ch6/targets"])


def test_missing_servo_armature_was_the_limit_cycle(quick):
    """The diagnostic without the servos' reflected rotor inertia: the truth tau_m rings and the
    CTF+L1 error is several times larger (docs/ch6.md: the model fix)."""
    _, _, m = quick
    for k in ("6.5/ctf_l1", "6.9/ctf_l1"):
        d = m[f"{k}/diagnostic_no_armature"]
        assert d["peak_excited_axis_error_deg"] > 3 * m[k]["peak_excited_axis_error_deg"]
        assert d["peak_tau_m_raw_mNm"] > 3 * m[k]["peak_tau_m_raw_mNm"]


def test_flown_parallel_vs_serial_pair(quick):
    _, _, m = quick
    par, ser = m["6.7/parallel"], m["6.7/serial"]
    r = ser["peak_excited_axis_error_deg"] / par["peak_excited_axis_error_deg"]
    assert 0.7 <= r <= 1.7  # the fair estimate's range, not the thesis' 6x
    assert par["peak_excited_axis_error_deg"] < 1.0 and ser["peak_excited_axis_error_deg"] < 1.0


def test_parallel_vs_serial_fair_pair_and_thesis_ratio(quick):
    _, _, m = quick
    rows = m["6.7/sensitivity"]

    def row(design, T, d):
        return next(r for r in rows if r["design"] == design and r["move_duration_s"] == T
                    and r["torque_definition"] == d)

    fair = row("compact", 0.5, "total")
    assert 0.7 <= fair["ratio_peak_dynamic_torque"] <= 1.7  # the independent estimate's range
    assert fair["ratio_peak_torque_change"] < 2.0
    assert row("compact+elbow_at_base", 0.5, "dynamic")["ratio_peak_torque_change"] < 1.0
    # the thesis' ~6x appears only with the mismatched definition on a slow move
    assert row("compact", 1.0, "mixed")["ratio_peak_torque_change"] > 5.0
    assert max(r["ratio_peak_torque_change"] for r in rows if r["torque_definition"] != "mixed") < 5.0
    assert m["6.7/delta_advantages"]["tool_orientation_change_serial_deg"] > 10


def test_serial_model_cross_check_static():
    """Static serial reaction = arm weight times its CoM lever (closed form) at the start pose."""
    from deltaquad import QuadParams

    arm, _ = ch6_serial.serial_design("compact")
    t, tau = ch6_serial.serial_reaction("compact", 1.0, "total")
    import deltaquad as dq

    q = dq.serial.inverse_kinematics(arm, np.array(ch6.MOVE_START), yaw_hint=math.pi / 2)
    _, f, _ = dq.serial.inverse_dynamics(arm, q[None], np.zeros((1, 3)), np.zeros((1, 3)))
    assert f[0, 2] == pytest.approx(-9.81 * (sum(arm.link_mass) + arm.payload_mass), rel=1e-9)
    assert np.isfinite(tau).all() and QuadParams().delta_mount_B[2] < 0


def test_new_controller_against_the_thesis_one_and_the_oracle(quick):
    """The servo-aware, previewed feedforward with the payload estimate (quick runs): the
    measured gains over the thesis' controller, and within reach of the oracle (the true
    reaction fed ahead). The issue's absolute targets are reported, checked against the
    metrics they quote (they do not all hold: docs/ch6.md says why)."""
    _, _, m = quick
    pk = "peak_excited_axis_error_deg"
    assert m["6.5/oracle"]["termination"] == "completed"
    assert m["6.3/ctf"][pk] / m["6.3/ctf_preview"][pk] >= 3.0
    assert m["6.3/baseline"][pk] / m["6.3/ctf_preview"][pk] >= 15.0
    for fig in ("6.5", "6.6"):
        assert m[f"{fig}/ctf_l1"][pk] / m[f"{fig}/ctf_l1_preview"][pk] >= 2.0, fig
    assert m["6.9/ctf_l1"][pk] / m["6.9/ctf_l1_preview"][pk] >= 2.0
    assert m["6.5/ctf_l1_preview"][pk] <= 1.5 * m["6.5/oracle"][pk]
    assert m["6.5/oracle_preview"]["termination"] == "completed"
    assert m["6.5/ctf_l1_preview"][pk] <= 2.0 * m["6.5/oracle_preview"][pk]
    assert m["6.5/ctf_l1_preview"]["max_ee_world_error_mm"] < 0.7 * m["6.5/ctf_l1"]["max_ee_world_error_mm"]
    for row in m["ch6/project_targets"]:
        metric = next(t[1] for t in __import__("deltaquad.studies.stabilisation.report", fromlist=["x"])
                      .PROJECT_TARGETS if t[0] == row["run"] and t[3] == row["target (project's)"])
        assert row["measured"] == m[row["run"]][metric]
        assert row["holds"] == (row["measured"] <= next(t[2] for t in __import__(
            "deltaquad.studies.stabilisation.report", fromlist=["x"]).PROJECT_TARGETS
            if t[0] == row["run"] and t[3] == row["target (project's)"]))


def test_payload_estimate_converges_in_flight(quick):
    """6.5/ctf_l1_preview: the estimate of the unknown 25 g is within 20 % 2 s after the
    settle hover starts, stays finite and in [0, payload_max] throughout."""
    from deltaquad.sim.logio import read_stream_numpy

    out, _, _ = quick
    s = read_stream_numpy(out / "ch6" / "6.5-ctf_l1_preview", "telemetry")
    t, mass = np.asarray(s["t"]), np.asarray(s["payload_mass"])
    assert np.isfinite(mass).all() and (mass >= 0).all() and (mass <= 0.2).all()
    after = mass[t >= 2.0]
    assert np.abs(after - 0.025).max() < 0.2 * 0.025


def test_ideal_servo_runs_are_flown(quick):
    """The thesis' assumption: 6.5 and 6.7/6.8 with ideal servos, reported beside 0.005 / 0.03 deg."""
    _, _, m = quick
    for k in ("6.5/ctf_l1_ideal", "6.7/parallel_ideal", "6.7/serial_ideal"):
        assert m[k]["termination"] == "completed", k
        assert 0 < m[k]["peak_excited_axis_error_deg"] < 5.0, k


def test_thesis_assumptions_one_at_a_time(quick):
    """6.5/ctf_l1_ideal with, one after the other, instantaneous rotors, no payload and setpoints
    at the control rate: each rung lowers the peak, the CTF's torque matches MuJoCo's reaction
    ever closer, and the oracle of the last rung bounds what any feedforward does there."""
    from deltaquad.studies.stabilisation import assumptions

    _, _, m = quick
    rows = m["6.5/assumptions"]
    assert [r["rung"] for r in rows] == list(range(len(assumptions.LADDER) + 1))
    assert all(r["termination"] == "completed" for r in rows)
    assert rows[0]["peak_excited_axis_error_deg"] == m["6.5/ctf_l1_ideal"]["peak_excited_axis_error_deg"]
    ctf = rows[:-1]
    peaks = [r["peak_excited_axis_error_deg"] for r in ctf]
    assert all(b < a for a, b in zip(peaks, peaks[1:])), peaks
    assert peaks[-1] < 0.4 * peaks[0], peaks
    res = [r["ctf_residual_relative"] for r in ctf]
    assert res[-1] < 0.03 and res[-1] < 0.2 * res[0], res   # the CTF's model within 3 % of MuJoCo's reaction
    assert rows[-1]["peak_excited_axis_error_deg"] <= peaks[-1]
    # what is left is mostly the position loop's own tilt command, answering the arm's momentum
    assert rows[-1]["peak_excited_axis_command_deg"] > 0.5 * rows[-1]["peak_excited_axis_error_deg"]
