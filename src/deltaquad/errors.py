"""Exceptions raised by deltaquad (all are ValueErrors: bad input, named)."""

from __future__ import annotations


class UnreachableError(ValueError):
    """A platform position (or joint vector) outside the manipulator's workspace.

    ``index`` is the row of the first offending point in a batch, ``point`` that
    point and ``reason`` the core status name (``unreachable``, ``joint_limit``,
    ``passive_limit``, ``singular``, ``invalid_input``).
    """

    def __init__(self, message: str, *, index: int, point, reason: str):
        super().__init__(message)
        self.index = index
        self.point = point
        self.reason = reason


class SingularError(ValueError):
    """A configuration too close to a kinematic singularity for the request."""

    def __init__(self, message: str, *, index: int, point):
        super().__init__(message)
        self.index = index
        self.point = point
