# The C interface of cycle.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.joint_limits cimport JointLimits

cpdef void initial_estimate(const double[:, :] J, const double[:] settings, double[:] est_out,
                            double[:, :, :] work) noexcept nogil
cpdef void dls_cycle(const double[:] q, const double[:] p, const double[:, :] R, const double[:, :] J,
                     const double[:] p_d, const double[:, :] R_d, const double[:] v_d, const double[:] est,
                     const double[:] settings, JointLimits limits, double period_s, double[:] est_out,
                     double[:] out, double[:, :, :] work) noexcept nogil
