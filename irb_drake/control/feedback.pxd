# The C interface of feedback.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void orientation_error(const double[:, :] R, const double[:, :] R_d, double[:] e_o) noexcept nogil
cpdef void pose_error(const double[:] p, const double[:, :] R, const double[:] p_d, const double[:, :] R_d,
                      double[:] e) noexcept nogil
cpdef double feedback_shaping(double sigma_hat, double epsilon, bint shaping) noexcept nogil
