"""Meshcat visualisation of the IRb 2000: the URDF geometry driven by joint positions.

The robot is a MultibodyPlant used for geometry only: a
``MultibodyPositionToGeometryPose`` turns the servo's ``joint_positions`` into
SceneGraph poses, and a ``MeshcatVisualizer`` draws them.
"""

from __future__ import annotations

import errno
import socket

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, Role, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from irb_drake.errors import InputError, quote
from irb_drake.model.robot import CONTROL_PERIOD_S
from irb_drake.model.urdf import add_irb2000

#: Meshcat listens on this machine only unless told otherwise (Drake's own default, "*", is every interface).
DEFAULT_MESHCAT_HOST = "127.0.0.1"
#: The port of ``irb-drake teleop``; a taken port is an error, not a silent move to the next one.
DEFAULT_MESHCAT_PORT = 7000

#: Height of the floor below the shoulder (the base frame) [m].
FLOOR_Z_M = -0.76


def start_meshcat(host: str = DEFAULT_MESHCAT_HOST, port: int | None = None) -> Meshcat:
    """A Meshcat server on ``host`` (default: loopback only) and ``port`` (None: the first free of 7000-7099).

    The page's address is printed with the same host.  A given ``port`` that
    is taken raises :class:`~irb_drake.errors.InputError` (``--port``).
    """
    _check_can_listen(host, port)
    params = MeshcatParams()
    params.host = host
    params.port = port
    params.web_url_pattern = "http://{host}:{port}" if host not in ("*", "") else "http://localhost:{port}"
    try:
        return Meshcat(params)
    except RuntimeError as err:  # a race with another server, or no free port in 7000-7099
        field = "--port" if port is not None else "--host"
        raise InputError(field, f"cannot start Meshcat on {quote(host)}: {err}") from None


def _check_can_listen(host: str, port: int | None) -> None:
    """Bind a socket as the server will, to report an unknown address or a taken port in words."""
    address = "0.0.0.0" if host in ("*", "") else host
    try:
        family = socket.getaddrinfo(address, None, type=socket.SOCK_STREAM)[0][0]
    except (socket.gaierror, UnicodeError):
        raise InputError("--host", f"{quote(host)} is not an address of this machine") from None
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        try:
            probe.bind((address, port or 0))
        except OSError as err:
            if err.errno == errno.EADDRINUSE:
                raise InputError("--port", f"port {port} on {quote(host)} is taken by another program") from None
            raise InputError("--host", f"cannot listen on {quote(host)}: {err.strerror or err}") from None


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
