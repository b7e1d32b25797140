"""Any arm's kinematics from a URDF or SDF, through Drake's MultibodyPlant, as a :class:`KinematicModel`.

The controlled joints and the end-effector frame are chosen by name; the base
frame is welded to the world, so poses and Jacobians are in the base frame.
Joints that are not controlled (a gripper's fingers, say) are held at their
default positions.  Position limits come from the model (a continuous joint has
none); speed limits come from the model or from ``speed_limits_rad_s``, and a
joint with neither is an error.

Pose and Jacobian come from the compiled :mod:`irb_drake.model.serial_chain`
when the controlled joints form one serial chain of revolute and prismatic
joints from the base frame to the end effector (read once from the plant, and
checked against it); otherwise, from Drake's ``CalcRelativeTransform`` and
``CalcJacobianSpatialVelocity`` of the end-effector frame's origin, rows reordered
to this package's ``[linear; angular]``.  :attr:`PlantKinematics.kinematics_source`
says which, and why.
"""

from __future__ import annotations

import contextlib
import functools
import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from irb_drake.errors import InputError, field_name, first_line, quote
from irb_drake.model.model_files import StagedModel, stage_model
from irb_drake.model.serial_chain import PRISMATIC, REVOLUTE, SerialChain

#: Arms of fewer joints cannot follow a six-dimensional task.
MIN_JOINTS = 6
#: The name of a plant's world frame, a valid base when the model has a fixed base of its own.
_WORLD_FRAME = "world"


@contextlib.contextmanager
def quiet_drake(level: int = logging.ERROR):
    """Drake's log messages below ``level`` hidden within the block: its parser warns once per tag it does not
    support (a URDF's ``safety_controller``, say), its Meshcat says where it listens."""
    logger = logging.getLogger("drake")
    before = logger.level
    logger.setLevel(level)
    try:
        yield
    finally:
        logger.setLevel(before)


def _attached_to_world(plant: MultibodyPlant, body) -> bool:
    world = plant.world_body()
    return any(
        {plant.get_joint(i).parent_body().index(), plant.get_joint(i).child_body().index()}
        == {world.index(), body.index()}
        for i in plant.GetJointIndices()
    )


class PlantKinematics:
    """A :class:`~irb_drake.model.kinematics.KinematicModel` backed by a MultibodyPlant."""

    def __init__(
        self,
        model_file: Path | str,
        end_effector_frame: str,
        base_frame: str,
        *,
        joints: Sequence[str] | None = None,
        wrist_joints: Sequence[str] | None = None,
        speed_limits_rad_s: Sequence[float] | None = None,
        packages: dict[str, Path | str] | None = None,
        position_limits_rad: Sequence[Sequence[float]] | None = None,
    ):
        """Parse ``model_file`` and select the joints.

        ``joints``: the controlled joints in order (default: the single-degree-of-freedom joints that move the end
        effector relative to the base, from the base on: not a hand's fingers, nor another arm).
        ``wrist_joints``: the two joints whose axes span the wrist normal of eq. 23 (default: the fourth- and
        third-last controlled joints, the first two of a spherical wrist).  ``packages`` maps ``package://`` names
        to folders.  ``position_limits_rad``, one ``[lower, upper]`` per controlled joint, and
        ``speed_limits_rad_s`` override the model's.  Bad input raises :class:`~irb_drake.errors.InputError`.
        """
        path = Path(model_file)
        #: What the model was parsed from: the file, its ``package://`` folders and the base frame.
        self.source: tuple[Path, dict[str, Path | str], str] | None = (path, dict(packages or {}), base_frame)
        #: The model's files as Drake reads them, checked and copied once (:func:`stage_model`).
        self._staged: StagedModel | None = None
        plant = MultibodyPlant(0.0)
        base = self.add_to_plant(plant, check_frames=(("robot.end_effector_frame", end_effector_frame),))
        try:
            plant.Finalize()
        except (RuntimeError, ValueError, SystemExit) as err:  # a kinematic loop, say
            raise InputError("robot.model", f"{quote(path.name)}: {first_line(err)}") from None
        self._select(
            plant,
            base,
            plant.GetFrameByName(end_effector_frame),
            path.name,
            joints,
            wrist_joints,
            speed_limits_rad_s,
            position_limits_rad,
        )
        self.name = path.stem

    def add_to_plant(
        self, plant: MultibodyPlant, *, check_frames: tuple[tuple[str, str], ...] = (), visual_only: bool = False
    ):
        """Parse this model's file into another, unfinalized ``plant`` (one for drawing, say), base welded to the
        world; returns the base frame.  Bad input raises :class:`~irb_drake.errors.InputError`.

        ``visual_only`` leaves out a URDF's ``<collision>`` elements: a SceneGraph refuses the STL meshes
        that many of them use for contact, and drawing needs none.
        """
        if self.source is None:
            raise ValueError("a model of a user's plant has no file to parse again")
        path, packages, base_frame = self.source
        if not path.is_file():
            raise InputError("robot.model", f"no such file: {quote(str(path))}")
        parser = Parser(plant)
        for name, folder in packages.items():
            if parser.package_map().Contains(name):
                raise InputError(f"robot.packages.{field_name(name)}", "is one of Drake's own packages")
            if not Path(folder).is_dir():
                raise InputError(f"robot.packages.{field_name(name)}", f"{quote(str(folder))} is not a folder")
        if self._staged is None:  # the user's packages are not given to Drake: it reads only the staged copy
            self._staged = stage_model(path, packages)
        staged = self._staged
        try:
            with quiet_drake():
                if visual_only and path.suffix.lower() == ".urdf":
                    parser.AddModelsFromString(staged.visual_urdf_text(), "urdf")
                else:
                    parser.AddModels(staged.path)
        except (RuntimeError, ValueError, SystemExit) as err:  # pydrake raises SystemExit where Drake's C++ aborts
            message = first_line(err).replace(str(staged.path), path.name)
            raise InputError("robot.model", f"cannot parse {quote(str(path))}: {message}") from None
        for field, name in (("robot.base_frame", base_frame), *check_frames):
            try:
                if not plant.HasFrameNamed(name):
                    raise InputError(field, f"no frame {quote(name)} in {quote(path.name)}")
            except RuntimeError:  # a name that frames of two models share
                raise InputError(
                    field, f"frames of more than one model of {quote(path.name)} are named {quote(name)}"
                ) from None
        base = plant.GetFrameByName(base_frame)
        world = base.body().index() == plant.world_body().index()
        if not world and not _attached_to_world(plant, base.body()):  # some URDFs have a world joint of their own
            plant.WeldFrames(plant.world_frame(), base, RigidTransform())
        return base

    @classmethod
    def with_default_base(
        cls, model_file: Path, end_effector_frame: str, base_frame: str | None, *, packages: dict | None = None
    ) -> PlantKinematics:
        """The constructor's model, with the base frame, when None, that of the parent body of the first joint."""
        if base_frame is None:
            scratch = cls(model_file, end_effector_frame, _WORLD_FRAME, packages=packages)
            base_frame = scratch.plant.GetJointByName(scratch.joint_names[0]).parent_body().body_frame().name()
        return cls(model_file, end_effector_frame, base_frame, packages=packages)

    @classmethod
    def from_plant(
        cls,
        plant: MultibodyPlant,
        frame_A,
        frame_E,
        *,
        joints: Sequence[str] | None = None,
        wrist_joints: Sequence[str] | None = None,
        speed_limits_rad_s: Sequence[float] | None = None,
        position_limits_rad: Sequence[Sequence[float]] | None = None,
        context=None,
    ) -> PlantKinematics:
        """The kinematics of ``frame_E`` in ``frame_A`` of a user's finalized ``plant`` (used, not copied).

        The joints and limits are chosen as in the constructor; the plant's other positions are held
        at their default values, or at those of the plant's ``context`` (which then holds its parameters too).
        """
        self = cls.__new__(cls)
        self.source = None
        self._staged = None
        self._select(
            plant,
            frame_A,
            frame_E,
            "the plant",
            joints,
            wrist_joints,
            speed_limits_rad_s,
            position_limits_rad,
            context,
        )
        self.name = frame_E.name()
        return self

    def _select(
        self,
        plant,
        base,
        end_effector,
        where,
        joints,
        wrist_joints,
        speed_limits_rad_s,
        position_limits_rad=None,
        context=None,
    ) -> None:
        self.plant = plant
        self._base = base
        self._end_effector = end_effector
        self._context = plant.CreateDefaultContext() if context is None else context
        if end_effector.index() == base.index():
            raise InputError("robot.end_effector_frame", f"{quote(end_effector.name())} is the base frame itself")
        names = list(joints) if joints is not None else self._path_joints()
        twice = sorted({name for name in names if names.count(name) > 1})
        if twice:
            raise InputError("robot.joints", f"{quote(twice[0])} is listed more than once")
        selected = []
        for name in names:
            if not self.plant.HasJointNamed(name):
                raise InputError("robot.joints", f"no joint {quote(name)} in {quote(where)}")
            joint = self.plant.GetJointByName(name)
            if joint.num_positions() != 1 or joint.num_velocities() != 1:
                raise InputError("robot.joints", f"{quote(name)} is not a joint of one degree of freedom")
            selected.append(joint)
        if len(selected) < MIN_JOINTS:
            raise InputError("robot.joints", f"needs at least {MIN_JOINTS} joints, got {len(selected)}")
        self.joint_names = tuple(j.name() for j in selected)
        self.num_joints = len(selected)
        self._q_index = np.array([j.position_start() for j in selected])
        self._v_index = np.array([j.velocity_start() for j in selected])
        self.lower_limits_rad = np.array([j.position_lower_limits()[0] for j in selected])
        self.upper_limits_rad = np.array([j.position_upper_limits()[0] for j in selected])
        if position_limits_rad is not None:
            self.lower_limits_rad, self.upper_limits_rad = self._position_limits(position_limits_rad)
        self.speed_limits_rad_s = self._speed_limits(selected, speed_limits_rad_s)
        self.wrist_joints = self._wrist(wrist_joints)
        self._q_all = self.plant.GetPositions(self._context).copy()
        #: The controlled joints as a compiled serial chain, or None (then :attr:`kinematics_source` says why).
        self.serial_chain, self.kinematics_source = self._serial_chain(selected)

    def _serial_chain(self, joints) -> tuple[SerialChain | None, str]:
        """The compiled chain of the controlled ``joints``, and the source of the kinematics in words; the chain
        is None, with the reason, where the joints are not one serial chain of revolute and prismatic joints
        from the base to the end effector (checked against the plant at a few configurations)."""
        kinds = {"revolute": REVOLUTE, "prismatic": PRISMATIC}
        for joint in joints:
            if joint.type_name() not in kinds:
                return None, f"MultibodyPlant: joint {joint.name()!r} is a {joint.type_name()} joint"
        context = self._context.Clone()  # the held joints where they are held
        fixed, axes, previous = [], [], self._base
        for joint in joints:
            fixed.append(self.plant.CalcRelativeTransform(context, previous, joint.frame_on_parent()).GetAsMatrix4())
            axis = joint.revolute_axis() if joint.type_name() == "revolute" else joint.translation_axis()
            axes.append(np.asarray(axis, dtype=float) / np.linalg.norm(axis))
            previous = joint.frame_on_child()
        tip = self.plant.CalcRelativeTransform(context, previous, self._end_effector).GetAsMatrix4()
        chain = SerialChain(
            np.array([kinds[j.type_name()] for j in joints], dtype=np.int64), np.array(fixed), np.array(axes), tip
        )
        lower = np.clip(self.lower_limits_rad, -np.pi, np.pi)  # a continuous joint's, or 1e308: one turn
        upper = np.clip(self.upper_limits_rad, lower, np.pi)
        for q in np.random.default_rng(0).uniform(lower, upper, size=(4, self.num_joints)):
            ours, plants = chain.pose_and_jacobian(q), self._plant_pose_and_jacobian(q)
            if max(float(np.abs(a - b).max()) for a, b in zip(ours, plants, strict=True)) > 1e-9:
                return None, "MultibodyPlant: the controlled joints are not one serial chain to the end effector"
        return chain, "compiled serial chain"

    @property
    def default_positions(self) -> np.ndarray:
        """All the plant's positions at their defaults (the held ones), shape (plant.num_positions(),)."""
        return self._q_all.copy()

    def controlled_positions(self, q_all: np.ndarray) -> np.ndarray:
        """The controlled joints' angles [rad] out of all the plant's positions."""
        return np.asarray(q_all, dtype=float)[self._q_index]

    def with_controlled(self, q_all: np.ndarray, q_rad: np.ndarray) -> np.ndarray:
        """A copy of all the plant's positions with the controlled joints set to ``q_rad``."""
        out = np.array(q_all, dtype=float)
        out[self._q_index] = q_rad
        return out

    def _path_joints(self) -> list[str]:
        """The joints that move the end effector relative to the base: the single-degree-of-freedom joints on the
        tree's path between their bodies, from the base to the end effector (a hand's fingers are not on it)."""
        plant = self.plant
        inboard = {}
        for index in plant.GetJointIndices():
            joint = plant.get_joint(index)
            inboard[joint.child_body().index()] = joint
        world = plant.world_body().index()

        def up(body) -> list:
            """The joints from ``body`` toward the world, each with the body on its parent side."""
            chain, index = [], body.index()
            while index != world and index in inboard:
                joint = inboard[index]
                chain.append(joint)
                index = joint.parent_body().index()
            return chain

        from_E, from_A = up(self._end_effector.body()), up(self._base.body())
        above_A = {j.index() for j in from_A}
        above_E = {j.index() for j in from_E}
        path = [j for j in from_A if j.index() not in above_E] + [
            j for j in reversed(from_E) if j.index() not in above_A
        ]
        return [j.name() for j in path if j.num_positions() == 1 and j.num_velocities() == 1]

    def _speed_limits(self, joints, override) -> np.ndarray:
        if override is not None:
            limits = np.array([float(x) for x in override])
            if limits.shape != (len(joints),):
                raise InputError("robot.speed_limits_rad_s", f"must have {len(joints)} elements, got {len(limits)}")
        else:
            limits = np.array([j.velocity_upper_limits()[0] for j in joints])
        for name, limit in zip(self.joint_names, limits, strict=True):
            if not (np.isfinite(limit) and limit > 0):
                raise InputError(
                    "robot.speed_limits_rad_s", f"joint {quote(name)} has no finite, positive speed limit ({limit:g})"
                )
        return limits

    def _position_limits(self, pairs) -> tuple[np.ndarray, np.ndarray]:
        field = "robot.position_limits_rad"
        limits = np.array([[float(x) for x in pair] for pair in pairs]) if len(pairs) else np.zeros((0, 2))
        if limits.shape != (self.num_joints, 2):
            raise InputError(field, f"must have {self.num_joints} pairs [lower, upper], got shape {limits.shape}")
        for name, (lower, upper) in zip(self.joint_names, limits, strict=True):
            if not lower < upper:  # NaN too
                raise InputError(field, f"joint {quote(name)}: lower {lower:g} must be below upper {upper:g}")
        return limits[:, 0].copy(), limits[:, 1].copy()

    def _wrist(self, wrist_joints) -> tuple[int, int]:
        if wrist_joints is None:
            return (self.num_joints - 3, self.num_joints - 2)
        names = list(wrist_joints)
        if len(names) != 2 or names[0] == names[1] or any(name not in self.joint_names for name in names):
            raise InputError("robot.wrist_joints", f"must name two different controlled joints, got {quote(names)}")
        return (self.joint_names.index(names[0]), self.joint_names.index(names[1]))

    def frame_pose_in_world(self, q_rad: np.ndarray, frame) -> RigidTransform:
        """``X_WF`` of a ``frame`` of the plant with the controlled joints at ``q_rad``."""
        self.plant.SetPositions(self._context, self.with_controlled(self._q_all, q_rad))
        return self.plant.CalcRelativeTransform(self._context, self.plant.world_frame(), frame)

    def pose_and_jacobian(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``p`` (3,) [m], ``R`` (3, 3) and ``J`` (6, n) ``[linear; angular]`` of the end effector, base frame:
        from the compiled chain where there is one (:attr:`kinematics_source`), else from the plant."""
        if self.serial_chain is not None:
            return self.serial_chain.pose_and_jacobian(q_rad)
        return self._plant_pose_and_jacobian(q_rad)

    def _plant_pose_and_jacobian(self, q_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`pose_and_jacobian` from MultibodyPlant's own calculations."""
        self.plant.SetPositions(self._context, self.with_controlled(self._q_all, q_rad))
        X_BE = self.plant.CalcRelativeTransform(self._context, self._base, self._end_effector)
        J_spatial = self.plant.CalcJacobianSpatialVelocity(
            self._context,
            JacobianWrtVariable.kV,
            self._end_effector,
            np.zeros(3),
            self._base,
            self._base,
        )
        J = np.vstack([J_spatial[3:, self._v_index], J_spatial[:3, self._v_index]])
        p = np.array(X_BE.translation(), dtype=float)
        R = np.array(X_BE.rotation().matrix(), dtype=float)
        return p, R, np.ascontiguousarray(J)


@functools.cache
def robot_model(robot) -> PlantKinematics:
    """The kinematic model of the arm of a ``[robot]`` table (an :class:`irb_drake.io.robot_spec.RobotSpec`), through
    MultibodyPlant, read once per process."""
    return PlantKinematics(
        robot.model,
        robot.end_effector_frame,
        robot.base_frame,
        joints=robot.joints,
        wrist_joints=robot.wrist_joints,
        speed_limits_rad_s=robot.speed_limits_rad_s,
        position_limits_rad=robot.position_limits_rad,
        packages=dict(robot.packages),
    )
