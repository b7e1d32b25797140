# The C interface of blended_line.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef (double, double, double) path_parameter(double t_s, double duration_s, double blend_s) noexcept nogil
cpdef void desired_motion_at(double t_s, const double[:] p0_m, const double[:] dp_m, double duration_s,
                             double blend_s, double[:] p_out, double[:] v_out) noexcept nogil
cpdef double cruise_speed_m_s(const double[:] dp_m, double duration_s, double blend_s) noexcept nogil
