# The C interface of servo.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.joint_limits cimport JointLimits

cpdef void initial_servo_state(const double[:] q0, const double[:] settings, double[:] state) noexcept nogil
cpdef void servo_step(const double[:] q, const double[:] dq, const double[:] settings, double[:] state,
                      double period_s, JointLimits limits, double[:] applied, unsigned char[:] saturated,
                      unsigned char[:] clamped) noexcept nogil

cdef class BoundServo:
    cdef const double[:] settings
    cdef double period_s
    cdef JointLimits limits
    cpdef void step(self, const double[:] q, const double[:] dq, double[:] state, double[:] applied,
                    unsigned char[:] saturated, unsigned char[:] clamped)
