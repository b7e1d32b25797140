# The C interface of singular_values.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void _batch(const double[:, :, :] A, double[:, :] s, double[:, ::1] work)
cpdef void monitor_values(const double[:, :] J, double w, const double[:] d, double[:] out,
                          double[:, :, :] work) noexcept nogil
cdef void _tall(const double[:, :] M, double[:, :] A) noexcept nogil
cpdef void _monitor_batch(const double[:, :, :] J, const double[:] w, const double[:, :] d, double[:, :] out,
                          double[:, :, ::1] work)
