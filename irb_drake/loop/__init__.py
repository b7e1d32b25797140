"""The closed loop without Drake: the closed-loop step, the batch engine, and compiling it once.

Pure numpy and Numba; the Drake Diagram (:mod:`irb_drake.sim`) runs the same
compiled functions, one per LeafSystem.
"""
