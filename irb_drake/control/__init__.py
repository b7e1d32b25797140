"""The control law of the paper, written once: compiled functions without the GIL, no pydrake.

Each module holds one group of the paper's equations (``docs/method.md``):

* :mod:`.linalg`: the normal equations and their Cholesky solution (eqs. 4, 28-30);
* :mod:`.svd`: the full SVD of small matrices (one-sided Jacobi), for the start and a baseline;
* :mod:`.damping`: the variable damping factor (eq. 10);
* :mod:`.estimator`: the on-line estimates of sigma5 and sigma6 (eqs. 11-17, 31-33);
* :mod:`.weighting`: the wrist weighting (eqs. 23-24);
* :mod:`.feedback`: the pose error and the gain shaping (eqs. 25-27);
* :mod:`.saturation`: the joint speed and range limits;
* :mod:`.faults`: the input fault gate;
* :mod:`.cycle`: one control cycle, combining them, and the start of the estimates.

The modules are Cython's pure-Python mode, compiled at install (:mod:`irb_drake.compiled`; with
``IRB_DRAKE_UNCOMPILED=1`` the same code runs as plain Python).  They work on scalars
and small arrays in place, in work space their callers allocate once, so the Drake LeafSystems,
the batch engine, teleoperation, the soak and the benchmarks all call the same code.
"""
