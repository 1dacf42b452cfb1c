"""deltaquad: design, model, simulate, control and fly a quadcopter carrying a
Delta parallel manipulator (after Haberfeld 2017).

The flight math lives in the C++ core (``deltaquad._core``); these modules give
it a Pythonic surface. Conventions (frames, units, geometry,
the API every version keeps) are in docs/conventions.md.
"""

from __future__ import annotations

import importlib.metadata

from . import delta, serial
from .errors import SingularError, UnreachableError
from .geometry import DeltaGeometry
from .inertia import DeltaInertia, SerialArm
from .vehicle import QuadParams

__all__ = ["DeltaGeometry", "DeltaInertia", "SerialArm", "QuadParams", "UnreachableError", "SingularError",
           "delta", "serial"]
__version__ = importlib.metadata.version("deltaquad")  # pyproject.toml's [project] version
