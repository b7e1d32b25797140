# The C interface of cycle.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef void initial_estimate(const double[:, :] J, const double[:] settings, double[:] est_out,
                            double[:, :, :] work) noexcept nogil
cpdef void dls_cycle(const double[:] q, const double[:] p, const double[:, :] R, const double[:, :] J,
                     const double[:] p_d, const double[:, :] R_d, const double[:] v_d, const double[:] est,
                     const double[:] settings, const double[:] lower, const double[:] upper,
                     const double[:] speed, double period_s, double[:] est_out, double[:] out,
                     double[:, :, :] work) noexcept nogil
