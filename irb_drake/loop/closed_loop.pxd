# The C interface of closed_loop.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.arm cimport Arm

cpdef void arm_kinematics(const double[:] q, Arm arm, double[:] p, double[:, :] R, double[:, :] J,
                          double[:, :, :] work) noexcept nogil
cpdef void descend_at_rest(const double[:] q, const double[:] p_d, const double[:, :] R_d, Arm arm, double[:] out,
                          double[:, :, :] work) noexcept nogil
cpdef void compiled_cycle(const double[:] q, const double[:] p_d, const double[:, :] R_d, const double[:] v_d,
                          const double[:] est, const double[:] settings, Arm arm, double period_s,
                          double[:] est_out, double[:] out, double[:, :, :] work) noexcept nogil
cpdef void closed_loop_step(const double[:] q, const double[:] p_d, const double[:, :] R_d, const double[:] v_d,
                            const double[:] est, const double[:] settings, Arm arm, double period_s,
                            double[:] est_out, double[:] out, double[:] applied, unsigned char[:] saturated,
                            unsigned char[:] clamped, const double[:] servo_settings, double[:] servo_state,
                            double[:, :, :] work) noexcept nogil
cdef class RunInputs:
    cdef readonly const double[:, :] q0
    cdef readonly const double[:, :] dp
    cdef readonly const double[:] duration
    cdef readonly const double[:] blend
    cdef readonly const double[:, :] servo_settings
    cdef readonly const long long[:] servo_size
    cdef readonly Py_ssize_t steps
    cdef readonly double period_s
cdef class RunLogs:
    cdef readonly double[:, :, :] q
    cdef readonly double[:, :, :] p_d
    cdef readonly const long long[:] out_columns
    cdef readonly double[:, :, :] out
    cdef readonly double[:, :, :] est
    cdef readonly double[:, :, :] applied
    cdef readonly unsigned char[:, :, :] saturated
    cdef readonly unsigned char[:, :, :] clamped
cdef class RunSpace:
    cdef double[:, ::1] state
    cdef double[:, ::1] estimates
    cdef double[:, ::1] R0
    cdef double[:, :, ::1] work
cpdef void simulate_runs(RunInputs inputs, RunLogs logs, Arm arm, const double[:, :] settings)
cdef void _simulate_run(Py_ssize_t r, RunInputs inputs, RunLogs logs, Arm arm, const double[:] settings,
                        RunSpace space) noexcept nogil
cdef Py_ssize_t _slot(Py_ssize_t kept, Py_ssize_t k) noexcept nogil
cdef void _jacobians(const double[:, :] q, Arm arm, double[:, :, :] J, double[:, :, :] work) noexcept nogil
cdef class BoundCycle:
    cdef const double[:] settings
    cdef Arm arm
    cdef double period_s
    cdef double[:, :, ::1] work
    cdef Py_ssize_t size
    cpdef void step(self, const double[:] q, const double[:] p_d, const double[:, :] R_d, const double[:] v_d,
                    const double[:] est, double[:] values)
