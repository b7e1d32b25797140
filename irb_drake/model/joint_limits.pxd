# The C interface of joint_limits.py (compiled by setup.py; see irb_drake/compiled.py).
cdef class JointLimits:
    cdef readonly const double[:] lower_rad
    cdef readonly const double[:] upper_rad
    cdef readonly const double[:] speed_rad_s
    cdef readonly Py_ssize_t num_joints
