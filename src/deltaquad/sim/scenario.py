"""Scenario files: TOML, one table per model, validated against the parameter
dataclasses. Every error names the field (dotted path), the value and the limit.

``load_scenario(path, overrides)``: ``path`` a file or a shipped scenario's name
(:func:`deltaquad.scenarios.find`), its ``base`` chain merged; ``overrides`` are ``"dotted.key=value"`` strings
(``--set``), the value parsed as TOML (``[2, 0, 0]``, ``0.04``, ``true``, ``"text"``;
a bare word is taken as a string), applied before validation.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..params import param
from ..trajectory import ARM_ACCEPTS, Trajectory
from ..vehicle import QuadParams
from ._mirror import check_finite, check_finite_positive, check_nonneg, check_rate, check_vector, fail
from .atmosphere import AtmosphereParams, WindParams
from .battery import BatteryParams
from .faults import Fault
from .params import PLANT_TIMESTEP
from .propulsion import PropulsionParams
from .radio import RadioParams
from .reference import TIME_MAX, TrajectoryError, parse_trajectory, setpoint_table
from .sensors import EstimatorParams, ImuParams, MocapParams, SensorSwitch
from .servo import ServoParams


class ScenarioError(ValueError):
    """A scenario field is unknown, of the wrong type or out of its limits."""


@dataclass(frozen=True)
class PhysicsSpec:
    timestep: float = param(PLANT_TIMESTEP, "s", "docs/simulator.md, Representation and step: the 2 ms step keeps the arm's "
                            "reaction within 0.8 % RMS of the fine-step truth; 0.001 is the 1 kHz fine plant")
    integrator: str = param("Euler", "-", "semi-implicit Euler (the loop splits mj_step1/mj_step2; not RK4)")
    delta_model: str = param("rods", "-", "docs/dynamics.md, Representations: the Delta in MuJoCo (rods: one rod "
                             "per parallelogram; pairs: both rods, the fine model; lumped: no rod bodies)")

    def __post_init__(self) -> None:
        check_finite_positive(self, "timestep")
        if self.timestep > 2e-3:
            raise fail(self, "timestep", self.timestep, "<= 0.002 s (physics at >= 500 Hz)")
        if self.integrator not in ("Euler", "implicitfast", "implicit"):
            raise fail(self, "integrator", self.integrator, "one of Euler, implicitfast, implicit")
        if self.delta_model not in ("pairs", "rods", "lumped"):
            raise fail(self, "delta_model", self.delta_model, "one of pairs, rods, lumped")


@dataclass(frozen=True)
class Rates:
    control_hz: float = param(500.0, "Hz", "Crazyflie firmware: attitude and rate loops at 500 Hz")

    def __post_init__(self) -> None:
        check_rate(self, "control_hz")


# s: logging.part_s's limit: a part's rows wait in memory until it is cut, 0.57 MB per simulated
# second at the default rates (hover with the Delta), 34 MB at 60 s
PART_S_MAX = 60.0


@dataclass(frozen=True)
class Logging:
    truth_hz: float = param(500.0, "Hz", "physics rate (the default; scenario_from_dict sets it from "
                            "physics.timestep): the truth as MuJoCo integrates it")
    motors_hz: float = param(500.0, "Hz", "physics rate (the default, as truth_hz)")
    battery_hz: float = param(500.0, "Hz", "physics rate (the default, as truth_hz; energy balance checks use it)")
    air_hz: float = param(100.0, "Hz", "assumed: wind and density change slowly")
    chunk_s: float = param(2.0, "s", "simulated time the C++ loop runs between hand-offs of its log rows "
                           "(progress bar; the wall-time check of part_wall_s runs at each hand-off)")
    part_s: float = param(10.0, "s", "simulated time per Parquet part, rounded to whole chunks "
                          "(max(1, round(part_s / chunk_s)) chunks), at most 60 s (the rows of a part wait in "
                          "memory until it is cut): fewer, larger parts cost less to write (logio). A kill "
                          "loses the rows since the last part and the parts still queued")
    part_wall_s: float = param(2.0, "s", "wall time after which the rows so far become a part before part_s, "
                               "checked at the end of each chunk (a kill of a slow run loses up to "
                               "max(part_wall_s, one chunk's wall time)); the part files then depend on the machine's speed, "
                               "their content does not; inf: by simulated time only (the same files every run)")

    def __post_init__(self) -> None:
        for name in ("truth_hz", "motors_hz", "battery_hz", "air_hz"):
            check_rate(self, name)
        check_finite_positive(self, "chunk_s")
        check_finite_positive(self, "part_s")
        if self.part_s > PART_S_MAX:
            raise fail(self, "part_s", self.part_s, f"<= {PART_S_MAX:g} s (a part's rows wait in memory until it is cut)")
        if not (isinstance(self.part_wall_s, (int, float)) and not isinstance(self.part_wall_s, bool)
                and self.part_wall_s > 0):
            raise fail(self, "part_wall_s", self.part_wall_s, "> 0 s (inf: by simulated time only)")


@dataclass(frozen=True)
class Initial:
    position: tuple = param((0.0, 0.0, 1.0), "m", "start in hover (default: the trajectory's start)")
    yaw: float = param(0.0, "rad", "initial heading (default: the trajectory's start)")

    def __post_init__(self) -> None:
        check_vector(self, "position")
        check_finite(self, "yaw")


@dataclass(frozen=True)
class PayloadEvent:
    t: float = param(0.0, "s", "time of the event (experiment time)")
    action: str = param("release", "-", "'release' or 'grasp'")

    def __post_init__(self) -> None:
        check_nonneg(self, "t")
        if self.action not in ("release", "grasp"):
            raise fail(self, "action", self.action, "'release' or 'grasp'")


@dataclass(frozen=True)
class Payload:
    mass: float = param(0.025, "kg", "thesis 6.1: 25 g payload, unknown to the controller")
    events: tuple = field(default=(), metadata={"unit": "-", "source": "grasp/release at run time (weld on/off)"})
    attached: bool = param(True, "-", "held at the start (weld on); false: it rests at payload.position")
    position: tuple = param((0.3, 0.0, 0.012), "m", "assumed: where a detached payload starts, in W (on the floor)")
    offset: tuple = param((0.0, 0.0, 0.0), "m", "assumed: payload centre at the platform centre; its offset from "
                          "there in the platform's axes (parallel to D; arm = 'delta' only)")

    def __post_init__(self) -> None:
        check_nonneg(self, "mass")
        check_vector(self, "position")
        off = check_vector(self, "offset")
        if max(abs(v) for v in off) > 0.1:
            raise fail(self, "offset", self.offset, "within +-0.1 m of the platform centre on each axis")
        evs = tuple(self.events)
        if not all(isinstance(e, PayloadEvent) for e in evs):
            raise fail(self, "events", self.events, "a list of {t, action}")
        object.__setattr__(self, "events", evs)


_KINDS = ("baseline", "ctf", "ctf_l1", "python")
# The core FlightController's parts per kind (thesis ch. 6: baseline PID cascade,
# + computed-torque feedforward, + L1 augmentation); explicit booleans override.
KIND_SWITCHES = {"baseline": (False, False), "ctf": (True, False), "ctf_l1": (True, True)}


def _opt_bool(obj, name: str) -> None:
    v = getattr(obj, name)
    if v is not None and not isinstance(v, bool):
        raise fail(obj, name, v, "true, false or absent (from kind)")


@dataclass(frozen=True)
class ControllerSpec:
    kind: str = param("baseline", "-", "'baseline' (core FlightController: PID cascade), 'ctf' (+ CTF), "
                      "'ctf_l1' (+ CTF + L1) or 'python' (a factory)")
    entry: str = param("", "-", "'module:factory' for kind = 'python'")
    impl: str = param("cpp", "-", "the FlightController kinds: 'cpp' (C++ port in the loop, default), 'mcu' (the flight "
                      "image on the emulated STM32F405, processor in the loop: deltaquad.sim.mcu) or 'host_float' "
                      "(the same C interface built for the host over the float core)")
    ctf: object = param(None, "-", "CTF on/off; absent: from kind")
    l1: object = param(None, "-", "L1 on/off; absent: from kind")
    position: object = param(None, "-", "position loop on/off; absent: on")
    ee_hold: object = param(None, "-", "end-effector world hold on/off (the Delta's platform, the serial arm's tool point); absent: off")
    ctf_model: str = param("full", "-", "the CTF's Delta model: 'full', 'lumped' or 'thesis' (eq. 3.7-3.9)")
    ee_max_correction: float = param(0.0, "m", "the end-effector hold's correction limit around the planned "
                                     "platform pose (EeHoldParams.max_correction); 0: unlimited (core default)")
    preview: bool = param(False, "-", "the setpoints carry the arm target ahead (ArmFeedforwardParams.servo_lead + "
                          "preview_lead) and the controller uses it (enable_preview)")
    servo_feedback: bool = param(False, "-", "the CTF's joint model corrected by the servos' present positions")
    payload_estimate: bool = param(False, "-", "the payload estimated and fed into the CTF model")
    force_ff: bool = param(False, "-", "the arm's reaction force into the position loop")
    com_hold: bool = param(False, "-", "the position loop holds the vehicle's centre of mass through the arm's "
                           "moves (enable_com_hold; the Delta's model)")
    gains: dict = field(default_factory=dict, metadata={
        "unit": "-", "source": "the tuned defaults of deltaquad.control.params; a nested table of "
        "FlightControllerParams fields replaces them, e.g. gains.attitude.roll.angle.kp = 4.0 (GAIN_PATHS)"})

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise fail(self, "kind", self.kind, "'baseline', 'ctf', 'ctf_l1' or 'python'")
        if self.kind == "python" and ":" not in self.entry:
            raise fail(self, "entry", self.entry, "'module:factory' when kind = 'python'")
        if self.impl not in ("cpp", "mcu", "host_float"):
            raise fail(self, "impl", self.impl, "'cpp', 'mcu' or 'host_float'")
        for name in ("ctf", "l1", "position", "ee_hold"):
            _opt_bool(self, name)
        if self.ctf_model not in ("full", "lumped", "thesis"):
            raise fail(self, "ctf_model", self.ctf_model, "'full', 'lumped' or 'thesis'")
        check_nonneg(self, "ee_max_correction")
        for name in ("preview", "servo_feedback", "payload_estimate", "force_ff", "com_hold"):
            if not isinstance(getattr(self, name), bool):
                raise fail(self, name, getattr(self, name), "true or false")
        if not isinstance(self.gains, dict):
            raise fail(self, "gains", self.gains, "a table of FlightControllerParams fields")
        if self.gains:
            from ..control.gains import with_gains

            try:
                with_gains(None, self.gains).native  # the core validates the tuned structs
            except ValueError as e:
                raise ScenarioError(f"controller.gains: {e}") from None

    def switches(self) -> dict:
        """The FlightController's enable_* flags this spec selects (kind, then explicit booleans)."""
        ctf, l1 = KIND_SWITCHES.get(self.kind, (False, False))
        return {"enable_ctf": ctf if self.ctf is None else self.ctf,
                "enable_l1": l1 if self.l1 is None else self.l1,
                "enable_position": True if self.position is None else self.position,
                "enable_ee_hold": False if self.ee_hold is None else self.ee_hold,
                "enable_preview": self.preview, "enable_servo_feedback": self.servo_feedback,
                "enable_payload_estimate": self.payload_estimate, "enable_force_ff": self.force_ff,
                "enable_com_hold": self.com_hold}


@dataclass(frozen=True)
class Disturbance:
    t: float = param(0.0, "s", "onset of the torque step (experiment time)")
    duration: float = param(math.inf, "s", "how long it acts (inf: to the end)")
    torque_B: tuple = param((0.0, 0.0, 0.0), "N m", "external torque on the airframe, body axes (0: none); "
                            "e.g. [0.0196, 0, 0], the thesis' 2 gf at 0.1 m")

    def __post_init__(self) -> None:
        check_nonneg(self, "t")
        if not (self.duration > 0):
            raise fail(self, "duration", self.duration, "> 0 s")
        check_vector(self, "torque_B")


@dataclass(frozen=True)
class Termination:
    crash_height: float = param(0.1, "m", "assumed: airframe centre below this height = crashed")
    max_tilt: float = param(1.4, "rad", "assumed: tilt beyond 80 deg = crashed")
    overload_altitude_loss: float = param(0.5, "m", "assumed: airframe this far below its reference for "
                                          "overload_time = overloaded (it cannot carry the load)")
    overload_time: float = param(1.0, "s", "assumed: how long the altitude loss or all four ESCs saturated "
                                 "(command >= 0.99) must last to end the run as overloaded")

    def __post_init__(self) -> None:
        check_finite(self, "crash_height")
        check_nonneg(self, "max_tilt")
        check_finite_positive(self, "overload_altitude_loss")
        check_finite_positive(self, "overload_time")


@dataclass(frozen=True)
class Scenario:
    name: str = param("unnamed", "-", "label")
    duration: float = param(10.0, "s", "experiment time after the settle hover (default: to the trajectory's "
                            "end, 10 s without segments)")
    seed: int = param(0, "-", "every random source derives from it")
    arm: str = param("delta", "-", "'delta' (the thesis vehicle, the Chapter-6 runs), 'serial' (6.1.4) or 'none' (airframe only)")
    vehicle: QuadParams = field(default_factory=QuadParams, metadata={"unit": "-", "source": "deltaquad.QuadParams"})
    physics: PhysicsSpec = field(default_factory=PhysicsSpec, metadata={"unit": "-", "source": "see PhysicsSpec"})
    rates: Rates = field(default_factory=Rates, metadata={"unit": "-", "source": "see Rates"})
    propulsion: PropulsionParams = field(default_factory=PropulsionParams, metadata={"unit": "-", "source": "-"})
    battery: BatteryParams = field(default_factory=BatteryParams, metadata={"unit": "-", "source": "-"})
    atmosphere: AtmosphereParams = field(default_factory=AtmosphereParams, metadata={"unit": "-", "source": "-"})
    wind: WindParams = field(default_factory=WindParams, metadata={"unit": "-", "source": "-"})
    sensors: SensorSwitch = field(default_factory=SensorSwitch, metadata={"unit": "-", "source": "-"})
    imu: ImuParams = field(default_factory=ImuParams, metadata={"unit": "-", "source": "-"})
    mocap: MocapParams = field(default_factory=MocapParams, metadata={"unit": "-", "source": "-"})
    estimator: EstimatorParams = field(default_factory=EstimatorParams, metadata={"unit": "-", "source": "-"})
    radio: RadioParams = field(default_factory=RadioParams, metadata={"unit": "-", "source": "-"})
    servo: ServoParams = field(default_factory=ServoParams, metadata={"unit": "-", "source": "-"})
    payload: Payload = field(default_factory=Payload, metadata={"unit": "-", "source": "-"})
    trajectory: Trajectory = field(default_factory=lambda: parse_trajectory({}, "delta"),
                                   metadata={"unit": "-", "source": "deltaquad.sim.reference"})
    initial: Initial = field(default_factory=Initial, metadata={"unit": "-", "source": "-"})
    controller: ControllerSpec = field(default_factory=ControllerSpec, metadata={"unit": "-", "source": "-"})
    disturbance: Disturbance = field(default_factory=Disturbance, metadata={"unit": "-", "source": "-"})
    termination: Termination = field(default_factory=Termination, metadata={"unit": "-", "source": "-"})
    logging: Logging = field(default_factory=Logging, metadata={"unit": "-", "source": "-"})
    faults: tuple = field(default=(), metadata={"unit": "-", "source": "[[faults]]: deltaquad.sim.faults.Fault"})

    def __post_init__(self) -> None:
        check_finite_positive(self, "duration")
        if self.duration > TIME_MAX:
            raise fail(self, "duration", self.duration, f"<= {TIME_MAX:g} s")
        fs = tuple(self.faults)
        if not all(isinstance(f, Fault) for f in fs):
            raise fail(self, "faults", self.faults, "a list of [[faults]] tables")
        object.__setattr__(self, "faults", fs)
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or not 0 <= self.seed < 2**63:
            raise fail(self, "seed", self.seed, "an integer within [0, 2^63)")
        if self.arm not in ("none", "delta", "serial"):
            raise fail(self, "arm", self.arm, "'none', 'delta' or 'serial'")
        if not isinstance(self.trajectory, Trajectory):
            raise fail(self, "trajectory", self.trajectory, "a deltaquad.trajectory.Trajectory")
        if self.trajectory.arm_kind not in ARM_ACCEPTS[self.arm]:
            raise fail(self, "trajectory", f"an arm track of kind {self.trajectory.arm_kind!r}",
                       f"{' or '.join(ARM_ACCEPTS[self.arm])} for arm = {self.arm!r}")

    @property
    def settle(self) -> float:
        """Seconds of hover before experiment time 0 (sim time = experiment time + settle)."""
        return self.trajectory.settle

    @property
    def sim_duration(self) -> float:
        """Simulated time: the settle hover and the experiment."""
        return self.trajectory.settle + self.duration


# ---------------------------------------------------------------- loading

def _convert(cls: type, raw: dict, path: str) -> Any:
    if not isinstance(raw, dict):
        raise ScenarioError(f"{path or 'scenario'} = {raw!r} is invalid: must be a table")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for key, value in raw.items():
        where = f"{path}.{key}" if path else key
        if key not in fields:
            raise ScenarioError(f"{where} is not a field of {cls.__name__} (known: {', '.join(fields)})")
        hint = hints[key]
        default = fields[key].default
        if isinstance(value, Trajectory):
            kwargs[key] = value
        elif dataclasses.is_dataclass(hint):
            kwargs[key] = _convert(hint, value, where)
        elif (cls.__name__, key) in (("Payload", "events"), ("Scenario", "faults")):
            item = {"events": PayloadEvent, "faults": Fault}[key]
            if not isinstance(value, list):
                raise ScenarioError(f"{where} = {value!r} is invalid: must be a list of tables")
            kwargs[key] = tuple(_convert(item, v, f"{where}[{i}]") for i, v in enumerate(value))
        else:
            kwargs[key] = _scalar(value, hint, default, where)
    try:
        return cls(**kwargs)
    except ScenarioError:
        raise
    except (ValueError, TypeError) as e:
        raise ScenarioError(f"{path or 'scenario'}: {e}") from None


def _scalar(value: Any, hint: Any, default: Any, where: str) -> Any:
    if hint is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{where} = {value!r} is invalid: must be true or false")
        return value
    if hint is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ScenarioError(f"{where} = {value!r} is invalid: must be an integer")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{where} = {value!r} is invalid: must be a number")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{where} = {value!r} is invalid: must be a string")
        return value
    if isinstance(default, tuple) or typing.get_origin(hint) is tuple or hint is tuple:
        if not isinstance(value, list) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                  for v in value):
            raise ScenarioError(f"{where} = {value!r} is invalid: must be a list of numbers")
        if isinstance(default, tuple) and len(value) != len(default):
            raise ScenarioError(f"{where} = {value!r} is invalid: must have {len(default)} numbers")
        return tuple(float(v) for v in value)
    return value


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b.c=value"`` -> (["a", "b", "c"], parsed value)."""
    if "=" not in text:
        raise ScenarioError(f"--set {text!r} is invalid: must be key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ScenarioError(f"--set {text!r} is invalid: the key must be a dotted path")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


def apply_overrides(raw: dict, overrides: list[str]) -> dict:
    for text in overrides:
        keys, value = parse_override(text)
        node = raw
        for k in keys[:-1]:
            child = node.setdefault(k, {})
            if not isinstance(child, dict):
                raise ScenarioError(f"--set {text!r} is invalid: {k} is not a table")
            node = child
        node[keys[-1]] = value
    return raw


def scenario_from_dict(raw: dict, overrides: list[str] | None = None, base_dir: str | Path | None = None,
                       name: str | None = None, plans: dict | None = None) -> Scenario:
    """A flight from its tables (a file's, its base merged in): ``overrides`` (``--set``)
    applied first; ``base_dir``: where the file is (plans are found relative to it);
    ``name``: the default name; ``plans``: planned references already at hand (mission file
    -> (reference, mission)), used instead of planning those files again. The initial pose
    defaults to the trajectory's start, the duration to the trajectory's end (10 s without
    segments); every arm setpoint must be reachable.
    """
    raw = apply_overrides(copy.deepcopy(raw), list(overrides or []))  # the caller's tables stay as they are
    arm = raw.get("arm", "delta")
    if arm not in ARM_ACCEPTS:
        raise ScenarioError(f"arm = {arm!r} is invalid: must be 'none', 'delta' or 'serial'")
    try:
        traj = parse_trajectory(raw.get("trajectory", {}), arm, Path(base_dir) if base_dir is not None else None,
                                plans=plans)
    except TrajectoryError as e:
        raise ScenarioError(str(e)) from None
    raw["trajectory"] = traj
    if name is not None:
        raw.setdefault("name", name)
    s = _convert(Scenario, raw, "")
    init = dict(raw.get("initial", {})) if isinstance(raw.get("initial"), dict) else {}
    changes: dict = {"trajectory": traj}
    if "position" not in init or "yaw" not in init:
        changes["initial"] = dataclasses.replace(
            s.initial, **({} if "position" in init else {"position": tuple(float(v) for v in traj.position.start)}),
            **({} if "yaw" in init else {"yaw": float(traj.yaw.start[0])}))
    if "duration" not in raw and traj.end_time > 0:
        changes["duration"] = traj.end_time
    s = dataclasses.replace(s, **changes)
    s = _rates_from_physics(s, raw)
    try:  # every arm setpoint reachable: the error names the point and its time
        setpoint_table(traj, s.arm, 1.0 / s.radio.rate_hz, s.duration)
    except ValueError as e:
        raise ScenarioError(str(e) if str(e).startswith("trajectory.") else f"trajectory.arm: {e}") from None
    return s


#: Rates that default to the physics rate (one sample per tick), the IMU's capped at its
#: 1 kHz (Crazyflie 2.0 firmware): table -> fields.
PHYSICS_RATE_DEFAULTS = {"imu": ("rate_hz",), "logging": ("truth_hz", "motors_hz", "battery_hz")}
IMU_MAX_HZ = 1000.0


def _rates_from_physics(s: Scenario, raw: dict) -> Scenario:
    """The rates of :data:`PHYSICS_RATE_DEFAULTS` the file does not give: the physics rate
    (500 Hz at the default 2 ms step, 1 kHz at 1 ms), the IMU's at most IMU_MAX_HZ."""
    hz = 1.0 / s.physics.timestep
    changes = {}
    for table, names in PHYSICS_RATE_DEFAULTS.items():
        given = raw.get(table) if isinstance(raw.get(table), dict) else {}
        sub = {n: (min(hz, IMU_MAX_HZ) if table == "imu" else hz) for n in names if n not in given}
        if sub:
            changes[table] = dataclasses.replace(getattr(s, table), **sub)
    return dataclasses.replace(s, **changes) if changes else s


def read_toml(path: str | Path) -> dict:
    """The TOML table of a user's file (deltaquad.scenarios' reader), or a ScenarioError naming
    the path and what is wrong (missing, a directory, unreadable, not UTF-8 text, not TOML)."""
    from ..scenarios import ScenarioFileError, _load

    try:
        return _load(Path(path))
    except ScenarioFileError as e:
        raise ScenarioError(str(e)) from None


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read a flight file (by path or shipped name; its ``base`` chain merged)."""
    from ..scenarios import ScenarioFileError, find, kind, read, scenario_name

    try:
        p = find(path)
        raw = read(p)
    except (FileNotFoundError, ScenarioFileError) as e:
        raise ScenarioError(str(e)) from None
    if kind(raw) != "flight":
        raise ScenarioError(f"{p}: is a planner mission, not a flight (deltaquad run plans it)")
    return scenario_from_dict(raw, overrides, base_dir=p.parent, name=scenario_name(p))


def scenario_to_dict(obj: Any) -> Any:
    """Plain data (for metrics.json / the log's metadata)."""
    if isinstance(obj, Trajectory):  # the table it was read from (+ a feedforward table given in code)
        d = scenario_to_dict(obj.spec)
        ff = obj.feedforward
        if ff is not None:
            d["feedforward"] = {"t": ff.t.tolist(), "torque_B": ff.torque_B.tolist(), "force_B": ff.force_B.tolist()}
        return d
    if isinstance(obj, dict):
        return {k: scenario_to_dict(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [scenario_to_dict(v) for v in obj]
    if dataclasses.is_dataclass(obj):
        return {f.name: scenario_to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [scenario_to_dict(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj
