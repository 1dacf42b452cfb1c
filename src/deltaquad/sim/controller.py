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
plant/include/dqp/flight_controller_port.hpp, no Python per step); ``controller.impl =
"python"`` runs the Python adapter deltaquad.control.sim_adapter instead (cross-checks).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

import numpy as np

from .. import _core, _plant
from .port import INPUT_FIELDS, OUTPUT_FIELDS, ControllerContext
from .scenario import ScenarioError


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


# The tunable parts of FlightControllerParams a scenario's ``controller.gains`` may set;
# the rest (airframe, mass, gravity, rates, the Delta's geometry and inertia) follows the
# simulated vehicle (control.sim_adapter.sim_params).
GAIN_ROOTS = ("attitude", "position", "l1", "ctf")
_NOT_GAINS = {("position", "mass"), ("position", "gravity"), ("l1", "Ts"), ("ctf", "geom"), ("ctf", "inertia"),
              ("ctf", "model")}


def with_gains(params, gains: dict, where: str = "controller.gains"):
    """``params`` (control.params.FlightControllerParams; None: its defaults) with the
    numbers of the nested table ``gains`` replaced, e.g. ``{"attitude": {"roll": {"angle":
    {"kp": 4.0}}}}``; a ValueError names a path that is not a tunable number."""
    import dataclasses
    import math

    from ..control.params import FlightControllerParams

    def rec(obj, table, path):
        if not isinstance(table, dict):
            raise ValueError(f"{where}.{'.'.join(path)} = {table!r} is invalid: must be a table")
        names = {f.name for f in dataclasses.fields(obj)}
        if not path:
            names &= set(GAIN_ROOTS)
        changes = {}
        for key, value in table.items():
            sub = (*path, key)
            dotted = f"{where}.{'.'.join(sub)}"
            if key not in names or sub[:2] in _NOT_GAINS:
                known = sorted(n for n in names if (*path, n)[:2] not in _NOT_GAINS)
                raise ValueError(f"{dotted} is not a gain of {type(obj).__name__} (known: {', '.join(known)})")
            cur = getattr(obj, key)
            if dataclasses.is_dataclass(cur):
                changes[key] = rec(cur, value, sub)
            elif isinstance(cur, bool):
                if not isinstance(value, bool):
                    raise ValueError(f"{dotted} = {value!r} is invalid: must be true or false")
                changes[key] = value
            elif isinstance(cur, float):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise ValueError(f"{dotted} = {value!r} is invalid: must be a finite number")
                changes[key] = float(value)
            else:
                raise ValueError(f"{dotted} is not a tunable number (a {type(cur).__name__})")
        return dataclasses.replace(obj, **changes)

    return rec(params if params is not None else FlightControllerParams(), gains, ())


def load_controller(kind: str, entry: str, context: ControllerContext, spec=None):
    """The controller of a scenario's ``[controller]`` table (``spec``: its ControllerSpec; when
    absent, the kind's defaults with the C++ port)."""
    if kind == "python":
        if ":" not in entry:
            raise ScenarioError(f"controller.entry = {entry!r} is invalid: must be 'module:factory'")
        mod, attr = entry.split(":", 1)
        return getattr(importlib.import_module(mod), attr)(context)
    if kind in ("baseline", "ctf", "ctf_l1"):
        if not hasattr(_core, "FlightController"):
            raise ScenarioError(f"controller.kind = {kind!r} is invalid in this build: it needs the core "
                                "FlightController (deltaquad._core.FlightController), not built yet; use "
                                "controller.kind = 'python' with controller.entry = 'module:factory'")
        from ..control.sim_adapter import CoreFlightControllerAdapter, sim_params
        from .scenario import ControllerSpec

        spec = spec if spec is not None else ControllerSpec(kind=kind)
        params = sim_params(context, ctf_model=spec.ctf_model, ee_max_correction=spec.ee_max_correction,
                            **spec.switches())
        if spec.gains:
            params = with_gains(params, spec.gains)
        if spec.impl == "python":
            return CoreFlightControllerAdapter(context, params, serial=context.serial)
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
