"""The robot: its kinematic table, closed-form kinematics and inverse kinematics, its URDF.

The bottom layer.  :mod:`.kinematics` defines :class:`~.kinematics.KinematicModel`,
the interface the controller sees.  Only :mod:`.urdf` needs pydrake.
"""
