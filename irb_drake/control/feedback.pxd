# The C interface of feedback.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void orientation_error(const double[:, :] R, const double[:, :] R_d, double[:] e_o) noexcept nogil
cpdef void pose_error(const double[:] p, const double[:, :] R, const double[:] p_d, const double[:, :] R_d,
                      double[:] e) noexcept nogil
cpdef bint spatial_within(const double[:] x, double translation_bound, double rotation_bound) noexcept nogil
cpdef double feedback_shaping(double sigma_hat, double epsilon, bint shaping) noexcept nogil
cdef void _shape_along(const double[:] u, double rho, double limit, double[:] c) noexcept nogil
cpdef void singular_direction_feedback(const double[:, :] Jt, const double[:] est, double epsilon, double lambda_max,
                                      double escape_speed_rad_s, bint shaping, bint track_sigma5, double[:] c, double[:] u6,
                                      double[:] u5) noexcept nogil
