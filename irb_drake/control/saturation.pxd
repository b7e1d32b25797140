# The C interface of saturation.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.joint_limits cimport JointLimits

cpdef (double, bint, bint) saturate_joint(double q, double dq, double max_step, double lower,
                                          double upper) noexcept nogil
cpdef void saturate_increments(const double[:] q, const double[:] dq, double period_s, JointLimits limits,
                               double[:] dq_out, unsigned char[:] speed_saturated,
                               unsigned char[:] range_clamped) noexcept nogil
