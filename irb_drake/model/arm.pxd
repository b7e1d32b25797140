# The C interface of arm.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.joint_limits cimport JointLimits

cdef class Arm:
    cdef readonly const double[:] geometry
    cdef readonly const long long[:] kinds
    cdef readonly const double[:, :, :] fixed
    cdef readonly const double[:, :] axes
    cdef readonly const double[:, :] tip
    cdef readonly JointLimits limits
    cdef readonly bint closed_form
