"""The controller plug-in point of the simulator (``plant/include/dqp/controller_port.hpp``).

Every control period the plant calls ``controller.step(inp, out)`` with two float64
arrays: ``inp`` holds what the vehicle knows (fields and offsets in
:data:`deltaquad.sim.port.INPUT_FIELDS`), ``out`` the ESC commands in [0, 1] and the servo
goals [rad] (:data:`~deltaquad.sim.port.OUTPUT_FIELDS`),
pre-filled with the previous command. ``controller.reset()`` (optional) runs at start;
``controller.telemetry_row(row) -> bool`` (optional) fills the telemetry stream's row
(``deltaquad._plant.TELEMETRY_COLUMNS``) after each step.

A controller is made by a factory ``factory(context: ControllerContext)``, named in the
scenario as ``controller.kind = "python"``, ``controller.entry = "module:factory"``.
``controller.kind = "baseline"``, ``"ctf"``, ``"ctf_l1"`` are the core's FlightController
(core/, thesis ch. 4) with those parts on (explicit ``ctf``/``l1``/``position``/``ee_hold``
booleans override): by default the C++ port in the loop (:class:`CppFlightController`,
plant/include/dqp/flight_controller_port.hpp, no Python per step), with the parameters of
:func:`sim_params`; ``controller.impl = "mcu"`` flies the flight image on the emulated STM32F405
(:mod:`deltaquad.sim.mcu`, processor in the loop), ``"host_float"`` the same C interface
built for the host over the float core.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from dataclasses import dataclass

import numpy as np

from .. import _plant
from ..control.gains import with_gains
from ..control.params import FlightControllerParams
from .port import ControllerContext
from .scenario import ScenarioError


def sim_params(ctx, params: FlightControllerParams | None = None, *, enable_ctf: bool = True,
               enable_l1: bool = True, enable_position: bool = True, enable_ee_hold: bool = False,
               ctf_model: str = "full", ee_max_correction: float | None = None, enable_preview: bool = False,
               enable_servo_feedback: bool = False, enable_payload_estimate: bool = False,
               enable_force_ff: bool = False, enable_com_hold: bool = False) -> FlightControllerParams:
    """The controller's parameters for the simulated vehicle of ``ctx`` (ControllerContext):
    its airframe, the mass it knows (payload excluded), total inertia +10 % for the arm, the
    L1 designed for the control period, and the switches. Serial arm: the CTF uses the
    serial-arm model (serial_arm_reaction), the Delta's inertia cancellation and end-effector
    hold are off, the joint command limits are the serial joints' (+-pi). ``ee_max_correction``
    [m]: EeHoldParams.max_correction (None: the one of ``params``; the scenario's
    ``controller.ee_max_correction``)."""
    p = params or FlightControllerParams()
    if ee_max_correction is not None:
        p = dataclasses.replace(p, ee_max_correction=float(ee_max_correction))
    arm = ctx.arm
    ctf = dataclasses.replace(p.ctf, model=ctf_model)
    ee_geom = p.ee_geom
    if arm == "serial":
        ctf = dataclasses.replace(ctf, inertia_cancellation=False)
        ee_geom = dataclasses.replace(ee_geom, theta_min=-math.pi, theta_max=math.pi)
        enable_ee_hold = False
    if arm == "none":
        enable_ctf = enable_ee_hold = False
    if getattr(ctx, "servo_ideal", False):
        # the thesis' assumption: the joints follow the goal; the CTF's servo model is the ideal
        # loop (sim.servo.IDEAL_OMEGA, critically damped) and the goal is sent every attitude step
        from .servo import IDEAL_OMEGA

        ideal = dataclasses.replace(ctf.servo, omega_n=IDEAL_OMEGA, zeta=1.0, acc_max=1e4)
        ctf = dataclasses.replace(ctf, servo=ideal)
        p = dataclasses.replace(p, servo_rate_hz=1.0 / ctx.control_dt,
                                arm_ff=dataclasses.replace(p.arm_ff, servo_lead=2.0 / IDEAL_OMEGA, servo=ideal))
    return dataclasses.replace(
        p, quad=ctx.quad, inertia_total=tuple(1.1 * np.asarray(ctx.quad.inertia)),
        position=dataclasses.replace(p.position, mass=ctx.mass, gravity=ctx.gravity),
        l1=dataclasses.replace(p.l1, Ts=ctx.control_dt), att_rate_hz=1.0 / ctx.control_dt, ctf=ctf,
        ee_geom=ee_geom, enable_ctf=enable_ctf, enable_l1=enable_l1, enable_position=enable_position,
        enable_ee_hold=enable_ee_hold, enable_preview=enable_preview, enable_servo_feedback=enable_servo_feedback,
        enable_payload_estimate=enable_payload_estimate, enable_force_ff=enable_force_ff,
        enable_com_hold=enable_com_hold)


@dataclass
class CppFlightController:
    """The core FlightController run by the C++ port inside the loop: ``attach`` hands
    ``params`` (control.params.FlightControllerParams) to ``Sim.set_flight_controller``."""

    params: object
    context: ControllerContext

    def attach(self, sim: _plant.Sim) -> None:
        ctx = self.context
        arm = {"none": 0, "delta": 1, "serial": 2}[ctx.arm]
        serial = ctx.serial.native if (ctx.arm == "serial" and ctx.serial is not None and self.params.enable_ctf) \
            else None
        sim.set_flight_controller(self.params.native, arm, float(ctx.quad.omega_max), float(ctx.v_nominal),
                                  float(ctx.gravity), serial, [float(v) for v in ctx.quad.delta_mount_B])

    def port(self) -> _plant.FlightControllerPort:
        """The same port stand-alone (step(inp, out) on arrays), for cross-checks."""
        ctx = self.context
        arm = {"none": 0, "delta": 1, "serial": 2}[ctx.arm]
        serial = ctx.serial.native if (ctx.arm == "serial" and ctx.serial is not None and self.params.enable_ctf) \
            else None
        return _plant.FlightControllerPort(self.params.native, arm, float(ctx.quad.omega_max), float(ctx.v_nominal),
                                           float(ctx.gravity), serial, [float(v) for v in ctx.quad.delta_mount_B])


def load_controller(kind: str, entry: str, context: ControllerContext, spec=None):
    """The controller of a scenario's ``[controller]`` table (``spec``: its ControllerSpec; when
    absent, the kind's defaults with the C++ port)."""
    if kind == "python":
        if ":" not in entry:
            raise ScenarioError(f"controller.entry = {entry!r} is invalid: must be 'module:factory'")
        mod, attr = entry.split(":", 1)
        if not mod or not all(part.isidentifier() for part in mod.split(".")) or not attr.isidentifier():
            raise ScenarioError(f"controller.entry = {entry!r} is invalid: must be 'module.path:factory' "
                                "(Python identifiers)")
        try:
            module = importlib.import_module(mod)
        except ModuleNotFoundError as e:
            raise ScenarioError(f"controller.entry = {entry!r} is invalid: no module {e.name!r} "
                                "on the Python path") from None
        factory = getattr(module, attr, None)
        if not callable(factory):
            raise ScenarioError(f"controller.entry = {entry!r} is invalid: module {mod!r} has no callable {attr!r}")
        return factory(context)
    if kind in ("baseline", "ctf", "ctf_l1"):
        from .scenario import ControllerSpec

        spec = spec if spec is not None else ControllerSpec(kind=kind)
        params = sim_params(context, ctf_model=spec.ctf_model, ee_max_correction=spec.ee_max_correction,
                            **spec.switches())
        if spec.gains:
            params = with_gains(params, spec.gains)
        if spec.impl == "mcu":
            from .mcu import McuFlightController

            return McuFlightController(params, context)
        if spec.impl == "host_float":
            from .mcu import HostFloatFlightController

            return HostFloatFlightController(params, context)
        return CppFlightController(params, context)
    raise ScenarioError(f"controller.kind = {kind!r} is invalid: must be 'baseline', 'ctf', 'ctf_l1' or 'python'")


def attach(sim: _plant.Sim, controller) -> tuple[np.ndarray, np.ndarray] | None:
    """Plug a controller into the C++ loop: the C++ FlightController port directly, a Python
    controller through its (inp, out) buffers (returned)."""
    if isinstance(controller, CppFlightController):
        controller.attach(sim)
        return None
    inp = np.zeros(_plant.CONTROLLER_INPUT_SIZE)
    out = np.zeros(_plant.CONTROLLER_OUTPUT_SIZE)
    sim.set_python_controller(controller.step, inp, out, getattr(controller, "reset", None),
                              getattr(controller, "telemetry_row", None))
    return inp, out
