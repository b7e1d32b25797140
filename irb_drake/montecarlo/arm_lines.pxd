# The C interface of arm_lines.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.arm cimport Arm

cdef double _smallest_of(double[:, :] S, double[:, :] C, double[:, :] V, double[:] s) noexcept nogil
cdef void _foot(const double[:] p, const double[:, :] J, Py_ssize_t a, Py_ssize_t b, double[:] x) noexcept nogil
cdef double _point_columns(const double[:] p, const double[:, :] J, const double[:] x, Py_ssize_t first,
                           Py_ssize_t count, double[:, :] S) noexcept nogil
cdef double _kind_measure(int kind, const double[:] p, const double[:, :] J, double[:, :] S, double[:, :] C,
                          double[:, :] V, double[:] s, double[:] x) noexcept nogil
cdef double _smallest_singular_value(const double[:] q, Arm arm, double[:, :, :] work, double[:, :] A,
                                     double[:, :] columns, double[:, :] V, double[:] s) noexcept nogil
cdef double _objective(const double[:] q, Arm arm, int kind, double[:, :, :] work, double[:, :] A,
                       double[:, :] columns, double[:, :] V, double[:] s, double[:, :] S, double[:, :] C,
                       double[:, :] V3, double[:] s3, double[:] x) noexcept nogil
cdef double _search(double[:] q, const long long[:, :] orders, const double[:] lower, const double[:] upper,
                    Arm arm, int kind, double span_rad, Py_ssize_t points, double threshold, double[:] trial,
                    double[:, :, :] work, double[:, :] A, double[:, :] columns, double[:, :] V,
                    double[:] s, double[:, :] S, double[:, :] C, double[:, :] V3, double[:] s3,
                    double[:] x) noexcept nogil
cdef bint _follow(double[:] q, const double[:, :] R_d, const double[:] p_from, const double[:] p_to, Arm arm,
                  Py_ssize_t substeps, Py_ssize_t iterations, double damping, double tolerance,
                  double[:, :, :] work, double[:] target, double[:] e, double[:] dq) noexcept nogil
