"""Flight control over the C++ core: baseline attitude cascade (thesis 4.2),
position loop, mixer (3.1.4), CTF (3.3, 4.4), L1 augmentation (4.3),
end-effector hold (3.4) and the FlightController that composes them.
Derivations and measured margins: docs/control.md.
"""

from __future__ import annotations

from . import analysis
from .controller import FlightController, flag_names
from .params import (AttitudeAxisParams, AttitudeParams, CtfParams, FlightControllerParams,
                     L1Params, PidParams, PositionParams, ServoModelParams)

__all__ = ["FlightController", "FlightControllerParams", "AttitudeParams", "AttitudeAxisParams", "PidParams",
           "PositionParams", "L1Params", "ServoModelParams", "CtfParams", "flag_names", "analysis"]
