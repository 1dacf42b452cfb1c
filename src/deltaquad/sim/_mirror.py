"""Helpers for the frozen dataclass mirrors of the plant's C++ parameter structs
(``plant/include/dqp/*.hpp``): every field with a unit and a source, validated in
``__post_init__``, copied field by field into the native struct by ``native()``."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from ..params import check_finite, check_finite_positive, check_range, fail

__all__ = ["check_finite", "check_finite_positive", "check_range", "fail", "check_vector", "check_nonneg",
           "check_rate", "to_native"]


def check_vector(obj: Any, name: str, n: int = 3, *, nonneg: bool = False, positive: bool = False) -> tuple:
    """The field as a tuple of ``n`` finite floats (stored back), or a ValueError naming it."""
    value = getattr(obj, name)
    try:
        v = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise fail(obj, name, value, f"{n} real numbers") from None
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise fail(obj, name, value, f"{n} finite numbers")
    if positive and not all(x > 0 for x in v):
        raise fail(obj, name, value, "all > 0")
    if nonneg and not all(x >= 0 for x in v):
        raise fail(obj, name, value, "all >= 0")
    object.__setattr__(obj, name, v)
    return v


def check_nonneg(obj: Any, name: str) -> float:
    v = check_finite(obj, name)
    if v < 0:
        raise fail(obj, name, getattr(obj, name), ">= 0")
    return v


def check_rate(obj: Any, name: str, max_hz: float = 1e5) -> float:
    v = check_finite_positive(obj, name)
    if v > max_hz:
        raise fail(obj, name, v, f"<= {max_hz:g} Hz")
    return v


def to_native(obj: Any, native: Any, skip: tuple[str, ...] = ()) -> Any:
    """Copy every dataclass field of ``obj`` that ``native`` has into it."""
    for f in dataclasses.fields(obj):
        if f.name in skip or not hasattr(native, f.name):
            continue
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            continue
        setattr(native, f.name, value)
    return native
