# The C interface of faults.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef int joint_positions_fault(const double[:] q, const double[:] lower, const double[:] upper) noexcept nogil
cdef int _rotation_fault(const double[:, :] R) noexcept nogil
cpdef int input_fault(const double[:] q, const double[:] p_d, const double[:, :] R_d, const double[:] v_d,
                      const double[:] lower, const double[:] upper) noexcept nogil
cpdef void stand_in_positions(const double[:] q, const double[:] lower, const double[:] upper,
                              double[:] q_out) noexcept nogil
cpdef void kinematics_point(const double[:] q, const double[:] lower, const double[:] upper,
                            double[:] q_out) noexcept nogil
