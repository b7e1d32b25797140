"""Validation of user input at the edge: one error type, a few checkers.

Every checker raises :class:`InputError` whose text is
``"<field>: <what is wrong>"``; the command line prints it as
``error: <field>: <what is wrong>`` and exits with code 2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .robot import IRB2000


class InputError(ValueError):
    """Invalid user input, naming the field and the allowed range."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


def _fmt(x: float) -> str:
    return f"{x:g}"


def check_number(
    field: str,
    value,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: bool = False,
    unit: str = "",
) -> float:
    """A finite real number within [minimum, maximum] (or (minimum, maximum])."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(field, f"must be a number, got {type(value).__name__} {value!r}")
    value = float(value)
    suffix = f" {unit}" if unit else ""
    if not math.isfinite(value):
        raise InputError(field, f"must be finite, got {value}")
    if minimum is not None:
        if exclusive_minimum and value <= minimum:
            raise InputError(field, f"must be > {_fmt(minimum)}{suffix}, got {_fmt(value)}")
        if not exclusive_minimum and value < minimum:
            raise InputError(field, f"must be >= {_fmt(minimum)}{suffix}, got {_fmt(value)}")
    if maximum is not None and value > maximum:
        raise InputError(field, f"must be <= {_fmt(maximum)}{suffix}, got {_fmt(value)}")
    return value


def check_vector(field: str, value, length: int, *, bound: float | None = None, unit: str = "") -> np.ndarray:
    """A list of ``length`` finite numbers, each of magnitude at most ``bound``."""
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
        raise InputError(field, f"must be a list of {length} numbers, got {type(value).__name__}")
    if len(value) != length:
        raise InputError(field, f"must have {length} elements, got {len(value)}")
    out = np.empty(length)
    for i, element in enumerate(value):
        maximum = bound
        minimum = -bound if bound is not None else None
        out[i] = check_number(f"{field}[{i}]", element, minimum=minimum, maximum=maximum, unit=unit)
    return out


def check_choice(field: str, value, choices: Sequence[str]) -> str:
    """One of the strings in ``choices``."""
    if not isinstance(value, str) or value not in choices:
        allowed = " | ".join(f'"{c}"' for c in choices)
        raise InputError(field, f"must be one of {allowed}, got {value!r}")
    return value


def check_bool(field: str, value) -> bool:
    """A boolean (TOML ``true`` / ``false``)."""
    if not isinstance(value, bool | np.bool_):
        raise InputError(field, f"must be true or false, got {value!r}")
    return bool(value)


def check_joint_positions(field: str, value) -> np.ndarray:
    """Six joint angles [rad], each inside its IRb 2000 range."""
    q = check_vector(field, value, 6, unit="rad")
    for i in range(6):
        lo, hi = IRB2000.q_min_rad[i], IRB2000.q_max_rad[i]
        if not lo <= q[i] <= hi:
            raise InputError(field, f"joint {i + 1} is {q[i]:g} rad, outside its range [{lo:g}, {hi:g}] rad")
    return q
