"""The signals a case run logs: their names, where in the Diagram they come from, and how they are stored.

The Drake Diagram's loggers (:func:`irb_drake.sim.builders.add_loggers`) and the
batch engine (:mod:`irb_drake.loop.closed_loop`) produce the same table.
"""

from __future__ import annotations

import numpy as np

#: Logged signals: log name -> (system attribute, output port name).  A case Diagram has no "monitor": it
#: computes that system's two signals from its logs after the run (``irb_drake.loop.telemetry.AFTER_THE_RUN``).
LOGGED_SIGNALS: dict[str, tuple[str, str]] = {
    "q": ("servo", "joint_positions"),
    "qdot": ("servo", "joint_velocities"),
    "speed_saturated": ("servo", "speed_saturated"),
    "range_clamped": ("servo", "range_clamped"),
    "qdot_command": ("controller", "joint_velocity_command"),
    "damping": ("controller", "damping"),
    "wrist_weight": ("controller", "wrist_weight"),
    "feedback_shaping": ("controller", "feedback_shaping"),
    "sigma_estimates": ("controller", "singular_value_estimates"),
    "translation_error": ("controller", "translation_error"),
    "orientation_error": ("controller", "orientation_error"),
    "estimate_crossing": ("controller", "estimate_crossing"),
    "damping_fallback": ("controller", "damping_fallback"),
    "fault": ("controller", "fault"),
    "p_desired": ("source", "desired_position"),
    "singular_values": ("monitor", "singular_values"),
    "jacobian_singular_values": ("monitor", "jacobian_singular_values"),
}


#: Logged 0/1 signals, stored as booleans.
FLAG_SIGNALS = frozenset({"speed_saturated", "range_clamped", "estimate_crossing", "damping_fallback", "leash_active"})
#: Logged integer signals (the fault bit mask of :mod:`irb_drake.control.faults`).
INTEGER_SIGNALS = frozenset({"fault"})


def log_array(name: str, data: np.ndarray) -> np.ndarray:
    """A logged signal in its stored form: components on the last axis, dropped for one-component signals;
    flags as booleans, the fault mask as integers, everything else as float64."""
    data = np.asarray(data)
    if data.shape[-1] == 1:
        data = data[..., 0]
    if name in FLAG_SIGNALS:
        return data > 0.5
    if name in INTEGER_SIGNALS:
        return np.rint(data).astype(np.int64)
    return data.astype(float)
