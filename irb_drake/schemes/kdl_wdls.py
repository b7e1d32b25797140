"""Orocos KDL's weighted damped least-squares velocity solver (``ChainIkSolverVel_wdls``).

KDL is used through PyKDL.  PyPI's ``pykdl`` is from 2018; Debian's
``python3-pykdl`` is current and installs ``PyKDL`` for the system Python
(``apt-get install python3-pykdl``).  :func:`import_pykdl` takes a regular
import first, then Debian's module file when its ABI tag matches this
interpreter, loading that one file without putting the system's packages on
the path.  The chain is built from the same modified-DH table as the URDF.

KDL's ``wdls`` damps with ``lambda_scaled = lambda sqrt(1 - (sigma_min / eps)^2)``
when the smallest singular value of the (weighted) Jacobian, from a full SVD,
is below ``eps``: the paper's variable damping (eq. 10) on the exact sigma6.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
from pathlib import Path

import numpy as np
from pydrake.systems.framework import LeafSystem

from irb_drake.io.parameters import IKParameters
from irb_drake.model.robot import IRB2000, RobotTable
from irb_drake.model.urdf import dh_joint_origin
from irb_drake.schemes.catalog import CatalogEntry, velocity_law_controller

DEBIAN_DIST_PACKAGES = Path("/usr/lib/python3/dist-packages")


def import_pykdl():
    """The PyKDL module, or raise ImportError with how to get it."""
    try:
        import PyKDL

        return PyKDL
    except ImportError:
        pass
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        candidate = DEBIAN_DIST_PACKAGES / f"PyKDL{suffix}"
        if candidate.exists():
            spec = importlib.util.spec_from_file_location("PyKDL", candidate)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            sys.modules["PyKDL"] = module
            return module
    raise ImportError(
        f"PyKDL is not importable for Python {sys.version_info.major}.{sys.version_info.minor}: "
        "install Debian's python3-pykdl (apt-get install python3-pykdl) on a Python of the same version"
    )


def _frame(kdl, translation: np.ndarray, rotation: np.ndarray):
    r = rotation
    return kdl.Frame(
        kdl.Rotation(r[0, 0], r[0, 1], r[0, 2], r[1, 0], r[1, 1], r[1, 2], r[2, 0], r[2, 1], r[2, 2]),
        kdl.Vector(*translation),
    )


def build_chain(kdl, robot: RobotTable = IRB2000):
    """A KDL chain of the arm: each joint turns about z after its DH row's fixed offset."""
    chain = kdl.Chain()
    for i in range(6):
        translation, rotation = dh_joint_origin(robot, i)
        # the offset sits before the joint: a fixed segment, then the revolute one
        chain.addSegment(kdl.Segment(kdl.Joint(kdl.Joint.Fixed), _frame(kdl, translation, rotation)))
        chain.addSegment(kdl.Segment(kdl.Joint(kdl.Joint.RotZ), kdl.Frame()))
    return chain


class KDLWeightedDLS:
    """``qdot = law(q, v)`` through ``ChainIkSolverVel_wdls`` with the paper's epsilon and lambda_max."""

    def __init__(self, *, epsilon: float, lambda_max: float, robot: RobotTable = IRB2000):
        self.kdl = import_pykdl()
        self.chain = build_chain(self.kdl, robot)
        self.solver = self.kdl.ChainIkSolverVel_wdls(self.chain)
        self.solver.setLambda(lambda_max)
        self.solver.setEps(epsilon)
        self._q = self.kdl.JntArray(6)
        self._qdot = self.kdl.JntArray(6)
        self.errors = 0

    def __call__(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        for i in range(6):
            self._q[i] = float(q[i])
        twist = self.kdl.Twist(self.kdl.Vector(*v[:3]), self.kdl.Vector(*v[3:]))
        if self.solver.CartToJnt(self._q, twist, self._qdot) < 0:
            self.errors += 1
            return np.zeros(6)
        return np.array([self._qdot[i] for i in range(6)])

    def forward_kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """KDL's pose of the chain's tip, to check the chain against the package's kinematics."""
        fk = self.kdl.ChainFkSolverPos_recursive(self.chain)
        joints = self.kdl.JntArray(6)
        for i in range(6):
            joints[i] = float(q[i])
        frame = self.kdl.Frame()
        fk.JntToCart(joints, frame)
        R = np.array([[frame.M[i, j] for j in range(3)] for i in range(3)])
        return np.array([frame.p[i] for i in range(3)]), R


def _controller(params: IKParameters) -> LeafSystem:
    law = KDLWeightedDLS(epsilon=params.epsilon, lambda_max=params.lambda_max)
    return velocity_law_controller("kdl_wdls", law, params)


RANK = 20
SCHEMES = (
    CatalogEntry(
        "kdl-wdls",
        "Orocos KDL ChainIkSolverVel_wdls",
        "KDL's weighted DLS through PyKDL, eps and lambda of the case",
        _controller,
        reads=("epsilon", "lambda_max", "feedback_gain"),
    ),
)
