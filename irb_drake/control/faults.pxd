# The C interface of faults.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.joint_limits cimport JointLimits

cpdef int joint_positions_fault(const double[:] q, JointLimits limits) noexcept nogil
cdef int _rotation_fault(const double[:, :] R) noexcept nogil
cpdef int input_fault(const double[:] q, const double[:] p_d, const double[:, :] R_d, const double[:] v_d,
                      JointLimits limits) noexcept nogil
cpdef void stand_in_positions(const double[:] q, JointLimits limits, double[:] q_out) noexcept nogil
cpdef void kinematics_point(const double[:] q, JointLimits limits, double[:] q_out) noexcept nogil
