# The C interface of trajectory_measures.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.arm cimport Arm

cdef void singular_values_along(const double[:, :] M, bint tall, double[:, :] A, double[:, :] columns,
                                 double[:, :] V, double[:] s, bint started) noexcept nogil
cpdef void _measure_runs(const double[:, :, :] q, Arm arm, const double[:, :] w, bint weighted, Py_ssize_t wrist_a,
                         Py_ssize_t wrist_b, double[:, :, :] positions, double[:, :, :, :] ends,
                         double[:, :, :] sigma,
                         double[:, :, :] tracked, double[:, :, :] work, double[:, :] A, double[:, :] columns,
                         double[:, :] V, double[:, :] V_w, double[:] d)
