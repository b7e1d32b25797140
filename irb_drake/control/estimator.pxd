# The C interface of estimator.py (compiled by setup.py; see irb_drake/compiled.py).
cdef double _normalised(const double[:] x, double lambda2, double[:] v_out) noexcept nogil
cpdef bint estimate_step(const double[:, :] G, const double[:] est, double lambda2, bint track_sigma5,
                         double[:] est_out, double[:, :] work) noexcept nogil
cpdef void estimate_from_svd(const double[:, :] J, double[:] est_out, double[:, :, :] work) noexcept nogil
cpdef void estimate_and_direction_from_svd(const double[:, :] J, double[:] est_out, double[:] u6_out,
                                           double[:, :, :] work) noexcept nogil
cdef void _svd_estimate(const double[:, :] J, double[:] est_out, double[:] u6_out,
                        double[:, :, :] work) noexcept nogil
