# The C interface of kernel_parts.py (compiled by setup.py; see irb_drake/compiled.py).
from irb_drake.model.arm cimport Arm
from irb_drake.model.joint_limits cimport JointLimits

cpdef void time_kinematics(Py_ssize_t repeats, const double[:, :] q, Arm arm, double[:, :, :] work)
cpdef long time_fault_gate(Py_ssize_t repeats, const double[:, :] q, const double[:, :] p_d,
                           const double[:, :] R_d, const double[:, :] v_d, JointLimits limits)
cpdef void time_weighting(Py_ssize_t repeats, const double[:, :, :] J, const double[:, :] est,
                          const double[:] settings, double[:, :, :] work)
cpdef void time_factored(Py_ssize_t repeats, const double[:, :, :] J, const double[:, :] v_d,
                         const double[:, :] est, double[:, :, :] work, bint estimates)
cpdef void time_law(Py_ssize_t repeats, const double[:, :] q, const double[:, :] p, const double[:, :, :] R,
                    const double[:, :, :] J, const double[:, :] p_d, const double[:, :] R_d,
                    const double[:, :] v_d, const double[:, :] est, const double[:] settings,
                    JointLimits limits, double period_s, double[:] est_out, double[:] out, double[:, :, :] work)
cpdef void time_servo(Py_ssize_t repeats, const double[:, :] q, const double[:, :] dq,
                      const double[:] servo_settings, double[:] state, double period_s, JointLimits limits,
                      double[:] applied, unsigned char[:] saturated, unsigned char[:] clamped)
cpdef void time_desired_motion(Py_ssize_t repeats, Py_ssize_t samples, const double[:] p0, const double[:] dp,
                               double duration_s, double blend_s, double period_s, double[:] p_d,
                               double[:] v_d)
cpdef void time_step(Py_ssize_t repeats, const double[:, :] q, const double[:, :] p_d, const double[:, :] R_d,
                     const double[:, :] v_d, const double[:, :] est, const double[:] settings, Arm arm,
                     double period_s, double[:] est_out, double[:] out, double[:] applied,
                     unsigned char[:] saturated, unsigned char[:] clamped, const double[:] servo_settings,
                     double[:] servo_state, double[:, :, :] work)
