# The C interface of svd.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void jacobi_svd(const double[:, :] A, double[:, :] columns, double[:, :] V, double[:] s,
                      bint with_vectors) noexcept nogil
