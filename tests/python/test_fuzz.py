"""Property-based fuzzing (hypothesis) of the library's entry points with hostile input:
NaN, +-inf, huge and tiny values, wrong shapes.

Each target must: not crash, not hang, return finite output wherever its contract
promises finite output, and raise only its documented error types (ValueError and its
subclasses UnreachableError / SingularError / ScenarioError; TypeError for a non-numeric
argument).

The suite runs a fixed, derandomised budget (``DQ_FUZZ_EXAMPLES``, default 150 per
target); ``DQ_FUZZ_EXAMPLES=100000 pytest tests/python/test_fuzz.py`` is the long run
(scripts/fuzz_long.sh; counts in docs/robustness.md).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import deltaquad as dq
from deltaquad import _core

EXAMPLES = int(os.environ.get("DQ_FUZZ_EXAMPLES", "150"))
FUZZ = settings(max_examples=EXAMPLES, derandomize=True, deadline=None, database=None,
                suppress_health_check=list(HealthCheck), print_blob=False)
ALLOWED = (ValueError, TypeError)

G = dq.DeltaGeometry()
M = dq.DeltaInertia()

# floats of every kind: ordinary workspace-sized values, tiny, huge, NaN, +-inf
_special = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, 1e-300, 1e300, -1e300, 1.7e308])
_near = st.floats(-0.4, 0.4, allow_nan=False)
anyfloat = st.one_of(_near, _special, st.floats(allow_nan=True, allow_infinity=True))
_shapes = st.sampled_from([(3,), (1, 3), (4, 3), (2,), (4,), (2, 2), (3, 3, 3), ()])


def arrays(shape_strategy=_shapes, elements=anyfloat):
    return shape_strategy.flatmap(lambda s: hnp.arrays(np.float64, s, elements=elements))


def vec3_batches(n=st.integers(1, 5)):
    return n.flatmap(lambda k: hnp.arrays(np.float64, (k, 3), elements=anyfloat))


def _well_shaped(a) -> bool:
    return a.ndim >= 1 and a.shape[-1] == 3


@FUZZ
@given(arrays())
def test_fuzz_ik(p):
    try:
        th = dq.delta.inverse_kinematics(G, p)
    except ALLOWED:
        th = None
    if th is not None:  # strict success: finite, and FK of it is the point
        assert np.isfinite(th).all()
        back = dq.delta.forward_kinematics(G, th, check_limits=False)
        assert np.allclose(back, p, atol=1e-9)
    if _well_shaped(p):
        th = dq.delta.inverse_kinematics(G, p, strict=False)
        row_ok = np.isfinite(th).all(axis=-1)
        assert (np.isnan(th[~row_ok])).all()  # a failed row is all NaN, never inf or garbage


@FUZZ
@given(arrays())
def test_fuzz_fk(theta):
    try:
        p = dq.delta.forward_kinematics(G, theta)
    except ALLOWED:
        return
    assert np.isfinite(p).all() and (p[..., 2] < 0).all()  # below the base


@FUZZ
@given(arrays())
def test_fuzz_jacobian(theta):
    for fn in (dq.delta.jacobian, dq.delta.inverse_jacobian):
        try:
            J = fn(G, theta)
        except ALLOWED:
            continue
        assert np.isfinite(J).all() and J.shape == theta.shape[:-1] + (3, 3)


@FUZZ
@given(vec3_batches(), anyfloat, anyfloat, st.sampled_from(["full", "lumped", "thesis"]),
       st.sampled_from([(0.0, 0.0, -0.04), (math.nan, 0.0, 0.0), (1e308, 1e308, 0.0)]))
def test_fuzz_base_reaction(p, vs, as_, model, mount):
    v = np.full_like(p, vs)
    a = np.full_like(p, as_)
    try:
        r = dq.delta.base_reaction(G, M, p, v, a, model=model, mount_offset_B=mount)
    except ALLOWED:
        return
    for f in (r.force_D, r.torque_D, r.force_B, r.torque_B, r.tau):
        assert np.isfinite(f).all()


SA = dq.SerialArm()


@FUZZ
@given(arrays(), st.sampled_from(["fk", "ik", "jac", "dyn"]))
def test_fuzz_serial_arm(x, which):
    try:
        if which == "fk":
            out = dq.serial.forward_kinematics(SA, x)
            if _well_shaped(x):
                # a row is finite or all NaN (never inf); finite whenever q2 + q3 cannot overflow
                fin = np.isfinite(out).all(axis=-1)
                assert np.isnan(out[~fin]).all()
                ok = np.isfinite(x).all(axis=-1) & (np.abs(x) < 1e300).all(axis=-1)
                assert fin[ok].all()
            return
        if which == "ik":
            out = dq.serial.inverse_kinematics(SA, x)
        elif which == "jac":
            out = dq.serial.jacobian(SA, x)
        else:
            out = dq.serial.inverse_dynamics(SA, x, np.zeros_like(x), np.zeros_like(x))
            out = getattr(out, "tau", out)
    except ALLOWED:
        return
    outs = out if isinstance(out, tuple) else (out,)
    for o in outs:
        assert np.isfinite(np.asarray(o, dtype=float)).all()


def _fc():
    fc = _core.FlightController()
    assert fc.init(_core.reference_flight_controller_params()) == _core.Status.ok
    return fc


_P = _core.reference_flight_controller_params()
_FC = _fc()


@FUZZ
@given(st.lists(st.tuples(anyfloat, st.lists(anyfloat, min_size=3, max_size=3),
                          st.sampled_from(["pos_W", "vel_W", "att", "rate_B", "accel_B", "sp_pos_W", "sp_vel_W",
                                           "sp_acc_W", "sp_att", "sp_ee_target_W", "sp_theta"])),
                min_size=1, max_size=6))
def test_fuzz_controller_step(steps):
    """Whatever the sensors and setpoints say: the rotor speeds stay finite within
    [0, omega_max] and the joint commands finite (no NaN reaches a motor or a servo)."""
    _FC.reset()
    for dt_raw, vec, field in steps:
        s, sp = _core.Sensors(), _core.Setpoints()
        target = sp if field.startswith("sp_") else s
        setattr(target, field.removeprefix("sp_"), list(vec))
        dt = 0.002 if not math.isfinite(dt_raw) or abs(dt_raw) > 1 else dt_raw
        sp.yaw = dt_raw
        sp.thrust = dt_raw
        out = _FC.step(dt, s, sp)
        omega = np.asarray(out.omega)
        assert np.isfinite(omega).all() and (omega >= 0).all() and (omega <= _P.quad.omega_max * (1 + 1e-9)).all()
        assert np.isfinite(np.asarray(out.omega_norm)).all()
        assert np.isfinite(np.asarray(out.theta_cmd)).all()


@FUZZ
@given(st.integers(1, 4), st.integers(1, 5), anyfloat, anyfloat, anyfloat)
def test_fuzz_planner_step(n, m, j, x, lam):
    from deltaquad.plan.step import resolve_step, weighted_step

    rng = np.random.default_rng(n * 7 + m)
    J = rng.normal(size=(n, m)) * (j if math.isfinite(j) and abs(j) < 1e6 else 1.0)
    J.flat[0] = j
    xdot = np.full(n, x)
    try:
        q = weighted_step(J, xdot, np.eye(n), np.eye(m), lam)
    except ALLOWED:
        return
    assert q.shape == (m,) and np.isfinite(q).all()
    q2, _ = resolve_step(J, xdot, np.eye(n), np.eye(m), lam)
    assert np.isfinite(q2).all()


_SCEN_KEYS = {
    "duration": anyfloat, "seed": st.one_of(st.integers(-5, 2**64), anyfloat), "arm": st.text(max_size=8),
    "name": st.text(max_size=8),
    "physics": st.fixed_dictionaries({"timestep": anyfloat}),
    "rates": st.fixed_dictionaries({"control_hz": anyfloat}),
    "battery": st.fixed_dictionaries({"soc_initial": anyfloat, "capacity_Ah": anyfloat}),
    "initial": st.fixed_dictionaries({"position": st.lists(anyfloat, max_size=4), "yaw": anyfloat}),
    "payload": st.fixed_dictionaries({"mass": anyfloat}),
    "wind": st.fixed_dictionaries({"mean": st.lists(anyfloat, max_size=4)}),
    "termination": st.fixed_dictionaries({"max_tilt": anyfloat, "overload_time": anyfloat}),
    "trajectory": st.fixed_dictionaries({"settle": anyfloat, "vehicle": st.fixed_dictionaries(
        {"position": st.lists(anyfloat, min_size=3, max_size=3), "yaw": anyfloat,
         "segments": st.lists(st.fixed_dictionaries({"t": anyfloat, "duration": anyfloat,
                                                      "profile": st.sampled_from(["linear", "min_jerk", "bogus"]),
                                                      "position": st.lists(anyfloat, min_size=3, max_size=3)}),
                              max_size=2)})}),
    "bogus_key": st.integers(),
    "controller": st.fixed_dictionaries({"kind": st.sampled_from(["baseline", "python", "evil", ""]),
                                         "entry": st.text(max_size=12)}),
}


@FUZZ
@given(st.dictionaries(st.sampled_from(sorted(_SCEN_KEYS)), st.none(), max_size=6).flatmap(
    lambda d: st.fixed_dictionaries({k: _SCEN_KEYS[k] for k in d})),
    st.lists(st.text(max_size=20), max_size=2))
def test_fuzz_scenario_loader(raw, overrides):
    from deltaquad.sim.reference import setpoint_table
    from deltaquad.sim.scenario import ScenarioError, scenario_from_dict

    try:
        s = scenario_from_dict(raw, overrides)
    except ScenarioError:
        return
    except ValueError as e:  # pragma: no cover - must be a ScenarioError
        pytest.fail(f"non-ScenarioError ValueError: {e!r}")
    assert "bogus_key" not in raw
    assert math.isfinite(s.duration) and s.duration > 0
    table = setpoint_table(s.trajectory, s.arm, 1.0 / s.radio.rate_hz, s.duration)
    assert np.isfinite(table).all()
    assert math.isfinite(s.initial.yaw)


def _port():
    from deltaquad.sim.controller import load_controller
    from deltaquad.sim.plant import build_plant
    from deltaquad.sim.scenario import load_scenario

    s = load_scenario("hover.toml", ["duration=0.1"])
    plant = build_plant(s)
    return load_controller("ctf_l1", "", plant.context, spec=s.controller).port()


_PORT = None
_PORT_FIELDS = None


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(["dt", "pos_W", "quat_WB", "omega_B", "sp_pos_W", "sp_arm", "battery_V",
                                           "arm_angle", "arm_load", "gyro_B", "accel_B", "imu_period", "mocap_period",
                                           "mocap_fixes", "radio_period", "radio_packets", "sp_yaw"]),
                          st.lists(anyfloat, min_size=4, max_size=4)),
                min_size=1, max_size=8), st.integers(1, 30))
def test_fuzz_controller_port(edits, repeat):
    """The C++ port with its health monitor (stuck-IMU, link and battery tests, holds,
    landings): whatever the plant hands it, ESC commands within [0, 1], servo goals finite."""
    global _PORT, _PORT_FIELDS
    from deltaquad import _plant
    from deltaquad.sim.port import INPUT_FIELDS

    if _PORT is None:
        _PORT = _port()
        _PORT_FIELDS = {k: slice(o, o + n) for k, (o, n) in INPUT_FIELDS.items()}
    _PORT.reset()
    inp = np.zeros(_plant.CONTROLLER_INPUT_SIZE)
    f = _PORT_FIELDS
    inp[f["dt"]], inp[f["quat_WB"]], inp[f["pos_W"]], inp[f["sp_pos_W"]] = 0.002, [1, 0, 0, 0], [0, 0, 1], [0, 0, 1]
    inp[f["sp_arm"]], inp[f["battery_V"]] = [0, 0, -0.18], 12.0
    inp[f["imu_period"]], inp[f["mocap_period"]], inp[f["radio_period"]] = 0.001, 0.01, 0.01
    out = np.zeros(_plant.CONTROLLER_OUTPUT_SIZE)
    for field, vals in edits:
        sl = f[field]
        inp[sl] = vals[: sl.stop - sl.start]
        for _ in range(repeat):  # repeated identical input: the stuck and stale tests fire
            _PORT.step(inp, out)
            assert np.isfinite(out).all() and (out[:4] >= 0).all() and (out[:4] <= 1).all()
