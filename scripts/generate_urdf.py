"""Write models/irb2000.urdf from the kinematic table in irb_drake/model/robot.py.

Run from anywhere: ``python scripts/generate_urdf.py``.  tests/model/test_urdf.py
fails when the committed file differs from what this script writes.
"""

from irb_drake.model.urdf import URDF_PATH, urdf_text

if __name__ == "__main__":
    URDF_PATH.parent.mkdir(parents=True, exist_ok=True)
    URDF_PATH.write_text(urdf_text())
    print(f"wrote {URDF_PATH}")
