# The C interface of svd.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void jacobi_svd(const double[:, :] A, double[:, :] columns, double[:, :] V, double[:] s,
                      bint with_vectors) noexcept nogil
cpdef void jacobi_svd_from(const double[:, :] A, const double[:, :] V0, double[:, :] columns, double[:, :] V,
                           double[:] s) noexcept nogil
cdef void _orthogonalise(double[:, :] columns, double[:, :] V, double[:] s, bint with_vectors) noexcept nogil
