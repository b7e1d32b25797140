"""Meshcat controls for teleoperation: twist sliders in, live controller status out."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from irb_drake.model.kinematics import IRB2000_KINEMATICS, KinematicModel

#: Radius of the distance-to-singularity marker on the tool [m] (the flange is 0.05 m).
MARKER_RADIUS_M = 0.045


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


#: Slider name, limit: linear [m/s] then angular [rad/s] components, base frame.
TWIST_SLIDERS = (
    ("vx [m/s]", 0.3),
    ("vy [m/s]", 0.3),
    ("vz [m/s]", 0.3),
    ("wx [rad/s]", 1.0),
    ("wy [rad/s]", 1.0),
    ("wz [rad/s]", 1.0),
)
STOP_BUTTON = "Stop (all sliders to 0)"
QUIT_BUTTON = "Quit"
STATUS_READOUTS = ("sigma5 estimate", "sigma6 estimate", "lambda (damping)", "w (wrist weight)")
MARKER = "/teleop/singularity_marker"


class MeshcatTwistSliders(LeafSystem):
    """Six Meshcat sliders for the end-effector twist, and a Stop button.

    .. code-block:: text

        (browser sliders) ──> meshcat_twist_sliders ──> velocity_command (6) [m/s; rad/s]

    The output is read from the sliders whenever it is evaluated (once per
    control period); a publish event sets all sliders back to zero after a
    click on Stop.  The system keeps no Python state: the click count lives in
    Meshcat and is reset there.
    """

    def __init__(self, meshcat: Meshcat, *, period_s: float = 0.05):
        super().__init__()
        self.set_name("meshcat_twist_sliders")
        self._meshcat = meshcat
        for name, limit in TWIST_SLIDERS:
            meshcat.AddSlider(name, -limit, limit, limit / 100.0, 0.0)
        meshcat.AddButton(STOP_BUTTON)
        self.DeclareVectorOutputPort("velocity_command", 6, self._calc, prerequisites_of_calc={self.time_ticket()})
        self.DeclarePeriodicPublishEvent(period_sec=period_s, offset_sec=0.0, publish=self._handle_stop)

    def _calc(self, context: Context, output: BasicVector):
        output.SetFromVector([self._meshcat.GetSliderValue(name) for name, _ in TWIST_SLIDERS])

    def _handle_stop(self, context: Context):
        """Every ``period_s``: after a click on Stop, all sliders to zero and the click count back to zero."""
        if self._meshcat.GetButtonClicks(STOP_BUTTON) > 0:
            for name, _ in TWIST_SLIDERS:
                self._meshcat.SetSliderValue(name, 0.0)
            self._meshcat.AddButton(STOP_BUTTON)  # an existing button: resets its click count


class MeshcatStatusDisplay(LeafSystem):
    """Shows the controller's sigma5/sigma6 estimates, lambda and w live in Meshcat.

    .. code-block:: text

        singular_value_estimates (2) ──>┌────────────────────────┐
        damping                  (1) ──>│ meshcat_status_display │  (read-only sliders and a
        wrist_weight             (1) ──>│                        │   marker on the tool coloured
        joint_positions          (n) ──>└────────────────────────┘   by sigma6_hat / epsilon)

    Publishes every ``period_s`` (default 0.1 s): the four values go to
    read-only sliders, and a sphere on the tool turns from green
    (sigma6_hat >= 4 epsilon) through yellow (epsilon) to red (0).
    """

    def __init__(
        self, meshcat: Meshcat, epsilon: float, *, period_s: float = 0.1, model: KinematicModel = IRB2000_KINEMATICS
    ):
        super().__init__()
        self.set_name("meshcat_status_display")
        self._meshcat = meshcat
        self._epsilon = float(epsilon)
        self._sigma = self.DeclareVectorInputPort("singular_value_estimates", 2)
        self._damping = self.DeclareVectorInputPort("damping", 1)
        self._weight = self.DeclareVectorInputPort("wrist_weight", 1)
        self._model = model
        self._q = self.DeclareVectorInputPort("joint_positions", model.num_joints)
        for name in STATUS_READOUTS:
            meshcat.AddSlider(name, 0.0, 1.0, 1e-4, 0.0)
        meshcat.SetObject(MARKER, Sphere(MARKER_RADIUS_M), Rgba(0.2, 0.8, 0.1, 1.0))
        self.DeclarePeriodicPublishEvent(period_sec=period_s, offset_sec=0.0, publish=self._publish)

    def values(self, context: Context) -> dict[str, float]:
        """The displayed values by readout name."""
        sigma5, sigma6 = self._sigma.Eval(context)
        return dict(
            zip(
                STATUS_READOUTS,
                (
                    float(sigma5),
                    float(sigma6),
                    float(self._damping.Eval(context)[0]),
                    float(self._weight.Eval(context)[0]),
                ),
                strict=True,
            )
        )

    def _publish(self, context: Context):
        values = self.values(context)
        for name, value in values.items():
            self._meshcat.SetSliderValue(name, float(np.clip(value, 0.0, 1.0)))
        c = singularity_colour(values["sigma6 estimate"], self._epsilon)
        self._meshcat.SetProperty(MARKER, "color", [c.r(), c.g(), c.b(), c.a()])
        self._meshcat.SetTransform(MARKER, RigidTransform(self._model.pose_and_jacobian(self._q.Eval(context))[0]))
