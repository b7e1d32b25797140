"""The committed URDF is the generated one, and Drake reads the table's limits from it."""

from __future__ import annotations

import numpy as np

from irb_drake.model.robot import IRB2000
from irb_drake.model.urdf import URDF_PATH, urdf_text


def test_committed_urdf_is_up_to_date():
    assert URDF_PATH.read_text() == urdf_text(), "run: python scripts/generate_urdf.py"


def test_plant_has_the_table_joint_limits(plant_and_context):
    plant, _ = plant_and_context
    assert plant.num_positions() == 6
    np.testing.assert_array_equal(plant.GetPositionLowerLimits(), IRB2000.lower_limits)
    np.testing.assert_array_equal(plant.GetPositionUpperLimits(), IRB2000.upper_limits)
    np.testing.assert_array_equal(plant.GetVelocityUpperLimits(), IRB2000.speed_limits)
    names = [plant.get_joint(plant.GetJointIndices()[i]).name() for i in range(6)]
    assert names[:6] == [f"joint_{i}" for i in range(1, 7)]


def test_every_moving_link_has_visual_geometry():
    text = urdf_text()
    for i in range(1, 7):
        link = text.split(f'<link name="link_{i}">')[1].split("</link>")[0]
        assert "<visual>" in link
