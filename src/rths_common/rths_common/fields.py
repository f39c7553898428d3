"""Validation of configuration values (plain Python): one error style for every package.

Each function takes the dotted name of the field (``truck.speed``, ``plant.coil.resistance_ohm``)
and the raw value (as YAML or ``--set`` gave it), and returns the converted value or raises
``ValueError("<field>: <what is wrong>, got <value>")``.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import numpy as np


def fail(field: str, msg: str) -> ValueError:
    return ValueError(f"{field}: {msg}" if field else msg)


def join(where: str, name: str) -> str:
    """``where.name`` (either may be empty)."""
    return ".".join(p for p in (where, name) if p)


def number(field: str, value: Any) -> float:
    """A finite float (not a bool, not None)."""
    if isinstance(value, bool) or value is None:
        raise fail(field, f"must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise fail(field, f"must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise fail(field, f"must be finite, got {value!r}")
    return x


def positive(field: str, value: Any) -> float:
    x = number(field, value)
    if not x > 0:
        raise fail(field, f"must be > 0, got {value!r}")
    return x


def nonnegative(field: str, value: Any) -> float:
    x = number(field, value)
    if not x >= 0:
        raise fail(field, f"must be >= 0, got {value!r}")
    return x


def integer(field: str, value: Any, minimum: int | None = None) -> int:
    """An int: ints, integral floats and digit strings are accepted; bools and None are not."""
    if isinstance(value, bool) or value is None:
        raise fail(field, f"must be an integer, got {value!r}")
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    elif isinstance(value, str) and value.strip().lstrip("+-").isdigit():
        value = int(value)
    if not isinstance(value, (int, np.integer)):
        raise fail(field, f"must be an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise fail(field, f"must be >= {minimum}, got {value!r}")
    return int(value)


def boolean(field: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise fail(field, f"must be true or false, got {value!r}")
    return value


def choice(field: str, value: Any, choices: Iterable[str]) -> str:
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        raise fail(field, f"must be one of {', '.join(choices)}, got {value!r}")
    return value


def numbers(field: str, value: Any) -> tuple[float, ...]:
    """A list of finite floats (a single number is a list of one)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, (list, tuple)):
        raise fail(field, f"must be a list of numbers, got {value!r}")
    return tuple(number(f"{field}[{i}]", v) for i, v in enumerate(value))


def known_keys(where: str, mapping: Mapping[str, Any] | None, known: Iterable[str]) -> dict:
    """``mapping`` as a dict after checking every key is known (None: empty)."""
    if mapping is None:
        return {}
    if not isinstance(mapping, Mapping):
        raise fail(where, f"must be a mapping, got {type(mapping).__name__}")
    known = list(known)
    for k in mapping:
        if k not in known:
            raise fail(join(where, str(k)), f"unknown field (known: {', '.join(sorted(known))})")
    return dict(mapping)
