"""Validation of user input at the edge: one error type, a few checkers.

Every checker raises :class:`InputError` whose text is
``"<field>: <what is wrong>"``; the command line prints it as
``error: <field>: <what is wrong>`` and exits with code 2.

The error type and the escaping of user text live in :mod:`irb_drake.errors`.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence

import numpy as np

from irb_drake.errors import InputError, quote
from irb_drake.model.robot import IRB2000

#: Largest magnitude of a float64; a number beyond it is refused before conversion.
MAX_FLOAT = sys.float_info.max


def format_against(value: float, bound: float) -> tuple[str, str]:
    """``value`` and ``bound`` printed with the fewest digits (6 at least) that tell them apart."""
    for digits in range(6, 18):
        a, b = f"{value:.{digits}g}", f"{bound:.{digits}g}"
        if a != b or value == bound:
            return a, b
    return repr(float(value)), repr(float(bound))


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
        raise InputError(field, f"must be a number, got {type(value).__name__} {quote(value)}")
    if isinstance(value, int | np.integer) and abs(int(value)) > MAX_FLOAT:
        digits = len(str(abs(int(value)))) if abs(int(value)) < 10**4000 else "over 4000"
        raise InputError(field, f"must be a finite number, got an integer of {digits} digits")
    value = float(value)
    suffix = f" {unit}" if unit else ""
    if not math.isfinite(value):
        raise InputError(field, f"must be finite, got {value}")
    if minimum is not None:
        if exclusive_minimum and value <= minimum:
            v, b = format_against(value, minimum)
            raise InputError(field, f"must be > {b}{suffix}, got {v}")
        if not exclusive_minimum and value < minimum:
            v, b = format_against(value, minimum)
            raise InputError(field, f"must be >= {b}{suffix}, got {v}")
    if maximum is not None and value > maximum:
        v, b = format_against(value, maximum)
        raise InputError(field, f"must be <= {b}{suffix}, got {v}")
    return value


def check_vector(field: str, value, length: int, *, bound: float | None = None, unit: str = "") -> np.ndarray:
    """A list of ``length`` finite numbers, each of magnitude at most ``bound``.

    The length is checked before any element is converted.
    """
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
        raise InputError(field, f"must be one of {allowed}, got {quote(value)}")
    return value


def check_bool(field: str, value) -> bool:
    """A boolean (TOML ``true`` / ``false``)."""
    if not isinstance(value, bool | np.bool_):
        raise InputError(field, f"must be true or false, got {quote(value)}")
    return bool(value)


def check_integer(field: str, value, *, minimum: int, maximum: int) -> int:
    """A whole number within [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(field, f"must be a whole number, got {quote(value)}")
    if not minimum <= int(value) <= maximum:
        shown = quote(int(value)) if abs(int(value)) < 10**30 else "a number of more than 30 digits"
        raise InputError(field, f"must be in [{minimum}, {maximum}], got {shown}")
    return int(value)


def check_joint_positions(field: str, value, model=None) -> np.ndarray:
    """One angle [rad] per joint of ``model`` (a kinematic model; default the IRb 2000), each finite and in range."""
    lower = IRB2000.q_min_rad if model is None else tuple(model.lower_limits_rad)
    upper = IRB2000.q_max_rad if model is None else tuple(model.upper_limits_rad)
    q = check_vector(field, value, len(lower), unit="rad")
    for i, (lo, hi) in enumerate(zip(lower, upper, strict=True)):
        if not lo <= q[i] <= hi:
            shown, _ = format_against(q[i], lo if q[i] < lo else hi)
            lo_text, hi_text = format_against(lo, q[i])[0], format_against(hi, q[i])[0]
            raise InputError(field, f"joint {i + 1} is {shown} rad, outside its range [{lo_text}, {hi_text}] rad")
    return q
