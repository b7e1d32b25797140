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
cpdef void _simulate_runs(const double[:, :] q0, const double[:, :] dp, const double[:] duration,
                          const double[:] blend, const double[:, :] settings, const double[:, :] servo_settings,
                          const long long[:] servo_size, Py_ssize_t steps, double period_s, Arm arm,
                          double[:, :, :] q_log, double[:, :, :] p_d_log, const long long[:] out_columns,
                          double[:, :, :] out_log, double[:, :, :] est_log, double[:, :, :] applied_log,
                          unsigned char[:, :, :] saturated_log, unsigned char[:, :, :] clamped_log,
                          double[:, ::1] state, double[:, ::1] estimates, double[:, ::1] R0,
                          double[:, :, ::1] work)
cdef void _simulate_run(Py_ssize_t r, const double[:, :] q0, const double[:, :] dp, const double[:] duration,
                        const double[:] blend, const double[:, :] settings, const double[:, :] servo_settings,
                        const long long[:] servo_size, Py_ssize_t steps, double period_s, Arm arm,
                        double[:, :, :] q_log, double[:, :, :] p_d_log, const long long[:] out_columns,
                        double[:, :, :] out_log, double[:, :, :] est_log, double[:, :, :] applied_log,
                        unsigned char[:, :, :] saturated_log, unsigned char[:, :, :] clamped_log,
                        double[:, ::1] state, double[:, ::1] estimates, double[:, ::1] R0,
                        double[:, :, ::1] work) noexcept nogil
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
