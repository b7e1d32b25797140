# The C interface of inverse_kinematics.py (compiled by setup.py; see irb_drake/compiled.py).
cdef double _angle_diff(double angle, double reference) noexcept nogil
cdef int _outside_mask(double* q, const double[:] lower, const double[:] upper) noexcept nogil
cdef int _outside_count(int mask) noexcept nogil
cpdef int closed_form_inverse(const double[:] p, const double[:, :] R, const double[:] q_ref,
                              const double[:] geometry, const double[:] lower, const double[:] upper,
                              double[:] q_out) noexcept nogil
