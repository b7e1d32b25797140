# The C interface of bounded_solve.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.joint_limits cimport JointLimits

cpdef void posture_velocity(const double[:] q, const double[:] settings, double[:] z) noexcept nogil
cpdef void posture_solution(const double[:, :] G, double[:] y, const double[:, :] J, const double[:] z,
                            bint posture, double[:] qdot, double[:] x) noexcept nogil
cpdef void velocity_bounds(const double[:] q, JointLimits limits, double period_s, double[:] lower,
                           double[:] upper) noexcept nogil
cpdef double speed_scale(const double[:] qdot, JointLimits limits) noexcept nogil
cdef void _free_system(const double[:, :] Jt, const double[:] v, const double[:] q_limited, const double[:] clamped,
                       double lambda2, double[:, :] Jf, double[:] r, double[:, :] M, double[:] y) noexcept nogil
cpdef bint clamped_solution(const double[:] q, const double[:, :] Jt, const double[:] v, double[:] z, double lambda2,
                            double floor2, bint posture, JointLimits limits, double period_s, const double[:] qdot,
                            double[:] q_limited, double[:, :, :] work) noexcept nogil
