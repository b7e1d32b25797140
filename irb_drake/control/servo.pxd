# The C interface of servo.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void initial_servo_state(const double[:] q0, const double[:] settings, double[:] state) noexcept nogil
cpdef void servo_step(const double[:] q, const double[:] dq, const double[:] settings, double[:] state,
                      double period_s, const double[:] lower, const double[:] upper, const double[:] speed,
                      double[:] applied, unsigned char[:] saturated, unsigned char[:] clamped) noexcept nogil

cdef class BoundServo:
    cdef const double[:] settings
    cdef double period_s
    cdef const double[:] lower
    cdef const double[:] upper
    cdef const double[:] speed
    cpdef void step(self, const double[:] q, const double[:] dq, double[:] state, double[:] applied,
                    unsigned char[:] saturated, unsigned char[:] clamped)
