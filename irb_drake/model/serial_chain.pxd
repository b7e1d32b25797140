# The C interface of serial_chain.py (compiled by setup.py; see irb_drake/compiled.py).
cdef void _right_multiply(double[:, :] R, const double* Q) noexcept nogil
cdef void _compose(double[:, :] R, double* t, const double[:, :] X) noexcept nogil
cdef void _rotate_about(double[:, :] R, const double[:] a, double angle) noexcept nogil
cpdef void chain_pose_and_jacobian(const double[:] q, const long long[:] kinds, const double[:, :, :] fixed,
                                   const double[:, :] axes, const double[:, :] tip, double[:] p, double[:, :] R,
                                   double[:, :] J, double[:, :] z, double[:, :] o) noexcept nogil
