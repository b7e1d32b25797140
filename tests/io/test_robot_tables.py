"""A case's ``[robot]`` table: bad tables and limits Drake would abort on are one line; ``run`` and ``animate``
read a model's meshes alike, and a mesh that links to a device is refused before loading.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from irb_drake.cli import main


def _ur5():
    from importlib.metadata import distribution

    share = Path(str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data")))
    return share, share / "robots/ur_description/urdf/ur5_robot.urdf"


def _case(tmp_path: Path, model: Path, robot_extra: str = "", share: Path | None = None) -> Path:
    packages = f'[robot.packages]\n"example-robot-data" = "{share}"\n' if share is not None else ""
    text = (
        'name = "ur5"\nq0 = [0.0, -1.2, 1.6, -1.9, -1.57, 0.0]\ndp = [0.05, 0.0, 0.0]\nduration = 0.3\nblend = 0.1\n'
        f'[ik]\nscheme = "dls"\n[robot]\nmodel = "{model}"\nend_effector_frame = "tool0"\nbase_frame = "base_link"\n'
        f"{robot_extra}{packages}"
    )
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("extra", "field", "message"),
    [
        ('[robot.packages]\nfoo = "/nonexistent"\n', "robot.packages.foo", "is not a folder"),
        ('[robot.packages]\ndrake = "/tmp"\n', "robot.packages.drake", "is one of Drake's own packages"),
        (
            'joints = ["shoulder_pan_joint", "shoulder_pan_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", '
            '"wrist_3_joint"]\n',
            "robot.joints",
            "is listed more than once",
        ),
        ('wrist_joints = ["wrist_1_joint", "wrist_1_joint"]\n', "robot.wrist_joints", "two different"),
    ],
)
def test_bad_robot_tables_are_one_line(tmp_path, capsys, extra, field, message):
    share, model = _ur5()
    path = _case(tmp_path, model, extra, None if "packages" in extra else share)
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {field}: ") and message in err[0], err


def test_an_end_effector_frame_equal_to_the_base_frame_is_refused(tmp_path, capsys):
    share, model = _ur5()
    path = _case(tmp_path, model, share=share)
    path.write_text(path.read_text().replace('end_effector_frame = "tool0"', 'end_effector_frame = "base_link"'))
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.startswith("error: robot.end_effector_frame: 'base_link' is the base frame")


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('lower="-3.14159265359" upper="3.14159265359"', 'lower="3.0" upper="-3.0"', "lower limit 3 above upper -3"),
        ('velocity="3.15"', 'velocity="-3.15"', "negative speed limit -3.15"),
    ],
)
def test_joint_limits_that_drake_would_abort_on_are_one_line(tmp_path, capsys, old, new, message):
    share, model = _ur5()
    bad = tmp_path / "ur5.urdf"
    bad.write_text(model.read_text().replace(old, new, 1))
    assert main(["run", str(_case(tmp_path, bad, share=share)), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: robot.model: joint ") and message in err[0], err


def _local_mesh_model(tmp_path: Path, mesh: str) -> Path:
    """The UR5 with its first visual mesh given as ``mesh``, a path relative to the model (or absolute)."""
    _, model = _ur5()
    text = model.read_text()
    first = "package://example-robot-data/robots/ur_description/meshes/ur5/visual/base.dae"
    path = tmp_path / "ur5.urdf"
    path.write_text(text.replace(first, mesh, 1))
    return path


@pytest.mark.parametrize("form", ["relative", "absolute"])
def test_animate_reads_the_mesh_paths_that_run_reads(tmp_path, capsys, form):
    share, _ = _ur5()
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "base.dae").write_bytes(
        (share / "robots/ur_description/meshes/ur5/visual/base.dae").read_bytes()
    )
    mesh = "meshes/base.dae" if form == "relative" else str(tmp_path / "meshes" / "base.dae")
    case = _case(tmp_path, _local_mesh_model(tmp_path, mesh), share=share)
    assert main(["run", str(case), "--out", str(tmp_path / "o")]) == 0
    assert main(["animate", str(case), "--out", str(tmp_path / "a.html")]) == 0, capsys.readouterr().err


def test_a_mesh_that_is_a_link_to_a_device_is_refused_before_loading(tmp_path, capsys):
    share, _ = _ur5()
    (tmp_path / "zero.dae").symlink_to("/dev/zero")
    case = _case(tmp_path, _local_mesh_model(tmp_path, "zero.dae"), share=share)
    for command in (
        ["run", str(case), "--out", str(tmp_path / "o")],
        ["animate", str(case), "--out", str(tmp_path / "a.html")],
    ):
        assert main(command) == 2
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith("error: robot.model: mesh ") and "not a regular file" in err[0]
