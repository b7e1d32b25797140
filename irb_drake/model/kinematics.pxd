# The C interface of kinematics.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void closed_form_kinematics(const double[:] q, const double[:] geometry, double[:] p, double[:, :] R,
                                  double[:, :] J, double[:] p_wc) noexcept nogil
cdef void _closed_form_batch(const double[:, :] q, const double[:] geometry, double[:, :] p, double[:, :, :] R,
                             double[:, :, :] J, double[:, :] p_wc) noexcept nogil
