# The C library's math functions the compiled modules call, declared here (with Cython's own declarations in
# libc/math.pxd) rather than cimported from Cython: pip installs Cython anew for every build, so a cimport of its
# files would make them newer than every module's C, and each install would compile everything again.
# libm.py gives the same names to the uncompiled sources.
cdef extern from "<math.h>" nogil:
    double acos(double x)
    double atan2(double y, double x)
    double copysign(double, double)
    double cos(double x)
    double exp(double x)
    double fabs(double x)
    double fmod(double x, double y)
    double hypot(double x, double y)
    const double pi "M_PI"
    double sin(double x)
    double sqrt(double x)
    bint isfinite(long double)
    bint isnan(long double)
