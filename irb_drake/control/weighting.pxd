# The C interface of weighting.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.control.layout cimport CycleSettings

cpdef double wrist_weight(double sigma_hat, double epsilon, double w_min) noexcept nogil
cpdef void wrist_normal(const double[:, :] J, Py_ssize_t joint_a, Py_ssize_t joint_b, double[:] n) noexcept nogil
cpdef void weight_vector(const double[:] d, double w, double[:] x) noexcept nogil
cpdef void weight_columns(const double[:] d, double w, double[:, :] X) noexcept nogil
cpdef void weighted_copy(const double[:] d, double w, const double[:, :] X, double[:, :] out) noexcept nogil
cpdef bint output_direction(const double[:, :] J, const double[:] est, Py_ssize_t vector_code,
                            double[:] u) noexcept nogil
cdef void weighting_direction(const double[:, :] J, const double[:] est, CycleSettings settings,
                              double[:] d) noexcept nogil
cdef void _wrist_directions(const double[:, :, :] J, Py_ssize_t joint_a, Py_ssize_t joint_b,
                            double[:, :] d) noexcept nogil
cdef void _weighted_batch(const double[:, :] d, const double[:] w, double[:, :, :] out) noexcept nogil
