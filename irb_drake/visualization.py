"""Meshcat visualisation of the IRb 2000: the URDF geometry driven by joint positions.

The robot is a MultibodyPlant used for geometry only: a
``MultibodyPositionToGeometryPose`` turns the servo's ``joint_positions`` into
SceneGraph poses, and a ``MeshcatVisualizer`` draws them.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from .robot import CONTROL_PERIOD_S
from .urdf import add_irb2000

#: Height of the floor below the shoulder (the base frame) [m].
FLOOR_Z_M = -0.76
#: Radius of the distance-to-singularity marker on the tool [m] (the flange is 0.05 m).
MARKER_RADIUS_M = 0.045


def add_robot_visualizer(
    builder: DiagramBuilder,
    joint_positions: OutputPort,
    meshcat: Meshcat,
    *,
    publish_period_s: float = CONTROL_PERIOD_S,
) -> MeshcatVisualizer:
    """Draw the IRb 2000 in ``meshcat`` at the joint angles of ``joint_positions`` (6) [rad]."""
    scene_graph = builder.AddSystem(SceneGraph())
    scene_graph.set_name("scene_graph")
    plant = MultibodyPlant(0.0)
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    add_irb2000(plant)
    plant.Finalize()
    to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(plant))
    to_pose.set_name("joint_positions_to_geometry_pose")
    builder.Connect(joint_positions, to_pose.get_input_port())
    builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id()))
    params = MeshcatVisualizerParams()
    params.publish_period = publish_period_s
    params.role = Role.kIllustration
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    set_default_view(meshcat)
    return visualizer


def set_default_view(meshcat: Meshcat) -> None:
    """Floor under the pedestal and a camera looking at the arm from the side."""
    meshcat.SetTransform("/Grid", RigidTransform([0.0, 0.0, FLOOR_Z_M]))
    meshcat.SetProperty("/Axes", "visible", False)
    meshcat.SetCameraPose(np.array([2.1, 0.0, 1.2]), np.array([0.05, 0.95, 0.35]))


def singularity_colour(sigma6: float, epsilon: float) -> Rgba:
    """Colour of the distance-to-singularity marker.

    Red at ``sigma6 = 0``, yellow at ``sigma6 = epsilon`` (the border of the
    singular region, where the damping starts), green from ``4 epsilon`` on
    (where the feedback is at full gain).
    """
    r = float(np.clip(sigma6 / epsilon, 0.0, 4.0))
    if r < 1.0:
        return Rgba(0.9, 0.75 * r, 0.05, 1.0)
    g = (r - 1.0) / 3.0
    return Rgba(0.9 * (1.0 - g), 0.75 + 0.05 * g, 0.05, 1.0)
