"""An arm as the compiled code reads it: its kinematics and its joint limits, one typed record.

The kinematics are the IRb 2000's closed form (:mod:`irb_drake.model.kinematics`, its ``geometry``) or a
serial chain read from a MultibodyPlant (:mod:`irb_drake.model.serial_chain`, its arrays); an arm of the closed
form has an empty chain.  The batch engine and the controller's compiled cycle take one :class:`Arm`.
"""

from __future__ import annotations

import cython
import numpy as np

from irb_drake.model.joint_limits import JointLimits, joint_limits
from irb_drake.model.kinematics import ClosedFormKinematics


def _frozen(x, dtype) -> np.ndarray:
    a = np.array(x, dtype=dtype)
    a.setflags(write=False)
    return a


@cython.cclass
class Arm:
    """``geometry`` (4,) of the closed form, or a chain: ``kinds`` (n,), ``fixed`` (n, 4, 4), ``axes`` (n, 3),
    ``tip`` (4, 4) (:class:`~irb_drake.model.serial_chain.SerialChain`); ``limits``, a :class:`JointLimits`."""

    def __init__(self, geometry, kinds, fixed, axes, tip, limits: JointLimits):
        self.geometry = _frozen(geometry, float)
        self.kinds = _frozen(kinds, np.int64)
        self.fixed = _frozen(fixed, float)
        self.axes = _frozen(axes, float)
        self.tip = _frozen(tip, float)
        self.limits = limits
        self.closed_form = self.kinds.shape[0] == 0

    def __reduce__(self):
        arrays = (np.asarray(self.geometry), np.asarray(self.kinds), np.asarray(self.fixed), np.asarray(self.axes))
        return (Arm, (*arrays, np.asarray(self.tip), self.limits))


def compiled_arm(model, limits: JointLimits | None = None) -> Arm | None:
    """The compiled arm of ``model``: a :class:`~irb_drake.model.kinematics.ClosedFormKinematics`, or a model with
    a compiled serial chain (``model.serial_chain``, as :class:`~irb_drake.model.plant_kinematics.PlantKinematics`
    has); None for any other model.  Its limits are the model's, or ``limits``."""
    limits = joint_limits(model) if limits is None else limits
    if isinstance(model, ClosedFormKinematics):
        return Arm(model.geometry, np.zeros(0, np.int64), np.zeros((0, 4, 4)), np.zeros((0, 3)), np.eye(4), limits)
    chain = getattr(model, "serial_chain", None)
    if chain is None:
        return None
    return Arm(np.zeros(4), chain.kinds, chain.fixed, chain.axes, chain.tip, limits)
