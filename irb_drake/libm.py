"""The C library's math functions and pi, which the compiled modules cimport (``libm.pxd``), for their uncompiled
sources: Python's own, which compute the same."""

from math import acos, atan2, copysign, cos, exp, fabs, fmod, hypot, isfinite, isnan, pi, sin, sqrt

__all__ = ["acos", "atan2", "copysign", "cos", "exp", "fabs", "fmod", "hypot", "isfinite", "isnan", "pi", "sin", "sqrt"]
