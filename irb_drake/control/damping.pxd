# The C interface of damping.py (compiled by setup.py; see irb_drake/compiled.py).
cpdef double damping_squared(double sigma_hat, double epsilon, double lambda_max, bint constant) noexcept nogil
