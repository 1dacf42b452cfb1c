"""Typed parameter objects: a unit and a source on every field.

Every parameter dataclass in deltaquad is frozen and declares each field with
:func:`param`, which records its unit and where the default comes from
(a datasheet, the thesis, or "assumed: <reason>"). :func:`describe` lists
them, and :func:`check_finite_positive` gives the uniform error message for bad
values: it names the class, the field, the value and the limit.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any


def param(default: Any, unit: str, source: str, **kwargs: Any) -> Any:
    """A dataclass field with ``unit`` and ``source`` metadata."""
    return dataclasses.field(default=default, metadata={"unit": unit, "source": source}, **kwargs)


def describe(obj: Any) -> list[dict[str, Any]]:
    """Rows ``{name, value, unit, source}`` for every field of a parameter object."""
    rows = []
    for f in dataclasses.fields(obj):
        rows.append(
            {
                "name": f.name,
                "value": getattr(obj, f.name),
                "unit": f.metadata.get("unit", ""),
                "source": f.metadata.get("source", ""),
            }
        )
    return rows


def _fail(obj: Any, name: str, value: Any, limit: str) -> ValueError:
    return ValueError(f"{type(obj).__name__}.{name} = {value!r} is invalid: must be {limit}")


def check_finite(obj: Any, name: str) -> float:
    value = getattr(obj, name)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise _fail(obj, name, value, "a real number") from None
    if not math.isfinite(v):
        raise _fail(obj, name, value, "finite")
    return v


def check_finite_positive(obj: Any, name: str) -> float:
    v = check_finite(obj, name)
    if not v > 0:
        raise _fail(obj, name, getattr(obj, name), "> 0")
    return v


def check_range(obj: Any, name: str, lo: float, hi: float, unit: str = "") -> float:
    v = check_finite(obj, name)
    if not lo <= v <= hi:
        raise _fail(obj, name, getattr(obj, name), f"within [{lo:g}, {hi:g}]{(' ' + unit) if unit else ''}")
    return v


def fail(obj: Any, name: str, value: Any, limit: str) -> ValueError:
    """The uniform invalid-parameter error (returned, for the caller to raise)."""
    return _fail(obj, name, value, limit)
