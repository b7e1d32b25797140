"""The ``[servo]`` table of a case file: which model of the joint servos the plant uses.

``model = "ideal"`` (the default) applies each commanded increment in the
period it is sent; ``"first_order"`` lets each joint follow its setpoint with
a first-order lag of ``time_constant_s``; ``"delay"`` applies each increment
``delay_periods`` periods late.  Every model keeps the paper's speed and range
limits (:mod:`irb_drake.control.servo`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irb_drake.control import servo
from irb_drake.errors import InputError, field_name, quote
from irb_drake.io.validation import check_integer, check_number

SERVO_MODELS = ("ideal", "first_order", "delay")
SERVO_FIELDS = ("model", "time_constant_s", "delay_periods")
#: Largest accepted lag [s] and delay [periods].
MAX_TIME_CONSTANT_S = 10.0
MAX_DELAY_PERIODS = 100


@dataclass(frozen=True)
class ServoSpec:
    """A servo model (see the module docstring)."""

    model: str = "ideal"
    time_constant_s: float | None = None
    """The first-order lag's time constant [s], > 0; ``"first_order"`` only."""
    delay_periods: int | None = None
    """The transport delay in whole control periods, >= 1; ``"delay"`` only."""

    def __post_init__(self):
        if self.model not in SERVO_MODELS:
            raise InputError("servo.model", f"must be one of {', '.join(SERVO_MODELS)}, got {quote(self.model)}")
        lag, delay = self.time_constant_s, self.delay_periods
        if self.model == "first_order":
            if lag is None:
                raise InputError("servo.time_constant_s", 'missing: model = "first_order" needs it')
            lag = check_number(
                "servo.time_constant_s",
                lag,
                minimum=0.0,
                exclusive_minimum=True,
                maximum=MAX_TIME_CONSTANT_S,
                unit="s",
            )
            object.__setattr__(self, "time_constant_s", float(lag))
        elif lag is not None:
            raise InputError("servo.time_constant_s", f'only for model = "first_order", not {quote(self.model)}')
        if self.model == "delay":
            if delay is None:
                raise InputError("servo.delay_periods", 'missing: model = "delay" needs it')
            object.__setattr__(
                self, "delay_periods", check_integer("servo.delay_periods", delay, minimum=1, maximum=MAX_DELAY_PERIODS)
            )
        elif delay is not None:
            raise InputError("servo.delay_periods", f'only for model = "delay", not {quote(self.model)}')

    @property
    def label(self) -> str:
        if self.model == "first_order":
            return f"first-order lag {float(self.time_constant_s or 0.0) * 1e3:g} ms"
        if self.model == "delay":
            return f"delay of {self.delay_periods} period{'s' * (self.delay_periods != 1)}"
        return "ideal"

    def settings(self) -> np.ndarray:
        """The settings vector of :func:`irb_drake.control.servo.servo_step`."""
        s = np.zeros(servo.SETTINGS_SIZE)
        s[servo.MODEL] = SERVO_MODELS.index(self.model)
        s[servo.TIME_CONSTANT] = self.time_constant_s or 0.0
        s[servo.DELAY] = self.delay_periods or 0
        return s

    def state_size(self, n: int) -> int:
        """Length of the servo's state beyond the joint angles, for ``n`` joints."""
        return servo.state_size(n, SERVO_MODELS.index(self.model), int(self.delay_periods or 0))

    @classmethod
    def from_table(cls, table) -> ServoSpec:
        if not isinstance(table, dict):
            raise InputError("servo", f"must be a table ([servo]), got {type(table).__name__}")
        extra = sorted(set(table) - set(SERVO_FIELDS), key=str)
        if extra:
            raise InputError(f"servo.{field_name(extra[0])}", f"unknown field; allowed: {', '.join(SERVO_FIELDS)}")
        return cls(**table)

    def to_table(self) -> dict:
        table: dict = {"model": self.model}
        if self.time_constant_s is not None:
            table["time_constant_s"] = self.time_constant_s
        if self.delay_periods is not None:
            table["delay_periods"] = self.delay_periods
        return table


IDEAL_SERVO = ServoSpec()
