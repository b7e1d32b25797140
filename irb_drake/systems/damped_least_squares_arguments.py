"""The drop-in's constructor arguments as Drake's integrator takes them: either of its two forms, positional or by
keyword, checked as Drake checks them, each problem one line; the parameters in any of the three forms it
accepts."""

from __future__ import annotations

import copy
import inspect
from numbers import Real

import numpy as np

from irb_drake.io.parameters import IKParameters
from irb_drake.systems.damped_least_squares_parameters import DampedLeastSquaresParameters

_P = inspect.Parameter


_LATER = (
    _P("time_step", _P.POSITIONAL_OR_KEYWORD),
    _P("parameters", _P.POSITIONAL_OR_KEYWORD, default=None),
    _P("robot_context", _P.POSITIONAL_OR_KEYWORD, default=None),
    _P("log_only_when_result_state_changes", _P.POSITIONAL_OR_KEYWORD, default=True),
)


#: Drake's two constructor forms, after ``robot``.
_WITH_FRAME_A = inspect.Signature(
    [_P("frame_A", _P.POSITIONAL_OR_KEYWORD), _P("frame_E", _P.POSITIONAL_OR_KEYWORD), *_LATER]
)


_IN_WORLD = inspect.Signature([_P("frame_E", _P.POSITIONAL_OR_KEYWORD), *_LATER])


def check_frames_and_step(robot, frame_A, frame_E, time_step) -> None:
    """Drake's preconditions, each a one-line ValueError: two distinct frames of ``robot``, a positive time step."""
    for name, frame in (("frame_A", frame_A), ("frame_E", frame_E)):
        if not hasattr(frame, "GetParentPlant") or frame.GetParentPlant() is not robot:
            raise ValueError(f"{name} must be a frame of robot, got {_frame_name(frame)} of another plant")
    if frame_E.index() == frame_A.index():
        raise ValueError(f"frame_E must differ from frame_A: both are {frame_E.name()!r}")
    positive = isinstance(time_step, Real) and not isinstance(time_step, bool) and np.isfinite(time_step)
    if not (positive and time_step > 0):
        raise ValueError(f"time_step must be a positive number of seconds, got {time_step!r}")


def _frame_name(frame) -> str:
    name = getattr(frame, "name", None)
    return repr(name()) if callable(name) else type(frame).__name__


def bind_arguments(args: tuple, kwargs: dict) -> inspect.BoundArguments:
    """Drake's arguments, either form, positional or by keyword."""
    with_A = "frame_A" in kwargs or (len(args) >= 2 and not isinstance(args[1], Real))
    signature = _WITH_FRAME_A if with_A else _IN_WORLD
    try:
        bound = signature.bind(*args, **kwargs)
    except TypeError as error:
        raise TypeError(
            f"DampedLeastSquaresIntegrator(): {error}; expected (robot, [frame_A,] frame_E, time_step[, parameters, "
            "robot_context, log_only_when_result_state_changes]), as Drake's integrator"
        ) from None
    bound.apply_defaults()
    return bound


def parameters_of(given) -> tuple[DampedLeastSquaresParameters, list[str]]:
    """Ours (copied), from :class:`IKParameters`, or from Drake's ``DifferentialInverseKinematicsParameters``."""
    if given is None:
        return DampedLeastSquaresParameters(), []
    if isinstance(given, DampedLeastSquaresParameters):
        return copy.copy(given), []
    if isinstance(given, IKParameters):
        return DampedLeastSquaresParameters(given), []
    if hasattr(given, "get_joint_centering_gain"):
        return DampedLeastSquaresParameters.from_drake(given)
    raise TypeError(
        "parameters: expected DampedLeastSquaresParameters, IKParameters or Drake's "
        f"DifferentialInverseKinematicsParameters, got {type(given).__name__}"
    )
