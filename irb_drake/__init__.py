"""Singularity-robust damped least-squares inverse kinematics (Chiaverini, Siciliano, Egeland 1994) in Drake."""

from irb_drake.compiled import install_source_finder, uncompiled, warn_if_stale

if uncompiled():
    install_source_finder()
else:
    warn_if_stale()
