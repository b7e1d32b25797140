# The C interface of singular_lines.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef Py_ssize_t line_timing_index(const long long[:] order, const double[:] travel_rad, const double[:] dp_m,
                                   const double[:] speed_limits_rad_s, const double[:] grid_s, double blend_fraction,
                                   double mean_speed_fraction, double max_speed_m_s) noexcept nogil
cdef bint _within(const double[:] q, const double[:] lower, const double[:] upper, double margin) noexcept nogil
cdef Py_ssize_t _line_search(int kind, const double[:, :] q_draws, const double[:, :] directions,
                        const double[:] half_lengths, const long long[:, :] orders, const double[:] geometry,
                        const double[:] lower, const double[:] upper, const double[:] speed_limits,
                        const double[:] grid_s, double margin_rad, double max_branch_rad, double blend_fraction,
                        double mean_speed_fraction, double max_speed_m_s, double[:] line, double[:] q_s, double[:] p,
                        double[:, :] R, double[:, :] J, double[:] p_wc, double[:] target, double[:] end,
                        double[:] travel, double[:] dp) noexcept nogil
