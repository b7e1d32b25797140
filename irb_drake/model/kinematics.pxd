# The C interface of kinematics.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void closed_form_kinematics(const double[:] q, const double[:] geometry, double[:] p, double[:, :] R,
                                  double[:, :] J, double[:] p_wc) noexcept nogil
cdef void _closed_form_batch(const double[:, :] q, const double[:] geometry, double[:, :] p, double[:, :, :] R,
                             double[:, :, :] J, double[:, :] p_wc) noexcept nogil
cpdef double shoulder_singular_angle(double q3_rad, const double[:] geometry, double q2_min_rad,
                                     double q2_max_rad) noexcept nogil
