# The C interface of linalg.py (compiled by setup.py; see irb_drake/compiled.py).
cdef void copy_into(double[:] dst, const double[:] src) noexcept nogil
cpdef void normal_equations(const double[:, :] J, const double[:] v, double lambda2, double[:, :] M,
                            double[:] y) noexcept nogil
cpdef void damped_gram(const double[:, :] A, double lambda2, bint rows_of_A, double[:, :] M) noexcept nogil
cpdef bint cholesky_upper(const double[:, :] M, double[:, :] G) noexcept nogil
cpdef void cholesky_solve(const double[:, :] G, const double[:] b, double[:] x) noexcept nogil
cpdef void damped_system(const double[:, :] J, const double[:] v, double lambda2, double[:, :] M,
                         double[:] y) noexcept nogil
cpdef void damped_solution(const double[:, :] G, const double[:] y, const double[:, :] J, double[:] qdot,
                           double[:] x) noexcept nogil
