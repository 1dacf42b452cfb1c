"""Faults declared in a scenario (``[[faults]]``), injected into the plant.

Each fault has a ``kind``, a start time ``t`` [s], a ``duration`` [s] (inf: to the
end; for ``battery_sag`` the ramp time of the damage, which then stays) and a
``magnitude`` whose unit depends on the kind; ``index`` picks a rotor (0..3) or a
servo (0..2), -1 all; ``vector`` is the gust's wind [m/s] in W. What each does in
the plant: plant/include/dqp/faults.hpp (the payload release is the MuJoCo weld
turning off, a payload event).

=================  ===========================================  ===============
kind               magnitude                                    default
=================  ===========================================  ===============
servo_stall        torque left, fraction of stall torque        1 (stuck)
servo_silent       -                                            -
imu_dropout        -                                            -
imu_stuck          -                                            -
mocap_loss         -                                            -
radio_blackout     -                                            -
battery_sag        extra internal resistance at the ramp end    0.2 ohm
motor_loss         fraction of thrust lost (rotor ``index``)    0.3
wind_gust          - (``vector`` [m/s])                         -
payload_release    -                                            -
=================  ===========================================  ===============
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import param
from ._mirror import check_finite, check_nonneg, check_vector, fail

#: Kind name -> the plant's dqp::FaultKind code.
KINDS = {"servo_stall": 1, "servo_silent": 2, "imu_dropout": 3, "imu_stuck": 4, "mocap_loss": 5,
         "radio_blackout": 6, "battery_sag": 7, "motor_loss": 8, "wind_gust": 9, "payload_release": 10}

#: (lower, upper, default) of the magnitude per kind; None: the kind has none.
MAGNITUDE = {"servo_stall": (0.0, 1.0, 1.0), "battery_sag": (0.0, 10.0, 0.2), "motor_loss": (0.0, 1.0, 0.3)}

#: Largest index per kind (rotors 0..3, servos 0..2); other kinds take none.
INDEX_MAX = {"servo_stall": 2, "servo_silent": 2, "motor_loss": 3}


@dataclass(frozen=True)
class Fault:
    kind: str = param("motor_loss", "-", "one of " + ", ".join(KINDS))
    t: float = param(0.0, "s", "onset")
    duration: float = param(math.inf, "s", "how long it acts (inf: to the end); battery_sag: ramp time")
    magnitude: float = param(math.nan, "see kind", "per kind (deltaquad.sim.faults.MAGNITUDE); absent: its default")
    index: int = param(-1, "-", "rotor 0..3 or servo 0..2 it hits; -1: all")
    vector: tuple = param((0.0, 0.0, 0.0), "m/s", "wind_gust: the gust in W")

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise fail(self, "kind", self.kind, "one of " + ", ".join(KINDS))
        check_nonneg(self, "t")
        if not (self.duration > 0):
            raise fail(self, "duration", self.duration, "> 0 s (inf: to the end)")
        if self.kind in MAGNITUDE:
            lo, hi, default = MAGNITUDE[self.kind]
            if math.isnan(self.magnitude):
                object.__setattr__(self, "magnitude", default)
            v = check_finite(self, "magnitude")
            if not lo <= v <= hi:
                raise fail(self, "magnitude", v, f"within [{lo:g}, {hi:g}] for kind = {self.kind!r}")
        elif not math.isnan(self.magnitude):
            raise fail(self, "magnitude", self.magnitude, f"absent for kind = {self.kind!r} (it has none)")
        if not isinstance(self.index, int) or isinstance(self.index, bool):
            raise fail(self, "index", self.index, "an integer")
        top = INDEX_MAX.get(self.kind)
        if top is None and self.index != -1:
            raise fail(self, "index", self.index, f"-1 for kind = {self.kind!r} (it hits no rotor or servo)")
        if top is not None and not -1 <= self.index <= top:
            raise fail(self, "index", self.index, f"within [-1, {top}] for kind = {self.kind!r}")
        if self.kind == "battery_sag" and not math.isfinite(self.duration):
            object.__setattr__(self, "duration", 1e-3)  # the whole damage at once
        v = check_vector(self, "vector")
        if self.kind != "wind_gust" and any(v):
            raise fail(self, "vector", self.vector, f"[0, 0, 0] for kind = {self.kind!r} (only wind_gust has one)")


def fault_rows(faults, dt: float, settle: float = 0.0) -> np.ndarray:
    """The plant's rows (F, 8) of every fault but the payload releases (events).

    Fault times are experiment time; the plant ticks count sim time = t + settle.
    """
    rows = []
    for f in faults:
        if f.kind == "payload_release":
            continue
        start = int(round((f.t + settle) / dt))
        end = int(round((f.t + settle + f.duration) / dt)) if math.isfinite(f.duration) else -1
        mag = 0.0 if math.isnan(f.magnitude) else f.magnitude
        rows.append([KINDS[f.kind], start, end, mag, f.index, *f.vector])
    return np.array(rows, dtype=float).reshape(-1, 8)


def release_events(faults, dt: float, n_ticks: int, settle: float = 0.0) -> list[list[int]]:
    """(tick, 0) payload-release events of the payload_release faults inside the run (times as in fault_rows)."""
    return [[int(round((f.t + settle) / dt)), 0] for f in faults
            if f.kind == "payload_release" and (f.t + settle) / dt < n_ticks]


__all__ = ["Fault", "KINDS", "MAGNITUDE", "fault_rows", "release_events"]
