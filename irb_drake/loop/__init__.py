"""The closed loop without Drake: the closed-loop step and the batch engine, compiled at install.

No pydrake; the Drake Diagram (:mod:`irb_drake.sim`) runs the same compiled functions, one per
LeafSystem.
"""
