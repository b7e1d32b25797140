"""What a model may name: every file Drake would open is a regular file under the limits, read once, staged."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from irb_drake.errors import InputError
from irb_drake.model.model_files import MAX_LINKS, stage_model
from irb_drake.model.plant_kinematics import PlantKinematics

from .small_arm import TRIANGLE_OBJ, urdf_text, write_case


def _animate(tmp_path: Path, case: Path) -> subprocess.CompletedProcess:
    """``irb-drake animate`` of ``case`` in a process of at most 4 GB that is killed after 90 s (a hang fails)."""

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    try:
        return subprocess.run(
            [sys.executable, "-m", "irb_drake.cli", "animate", str(case), "--out", str(tmp_path / "a.html")],
            capture_output=True,
            text=True,
            timeout=90,
            preexec_fn=limit,
        )
    except subprocess.TimeoutExpired:
        pytest.fail("animate hung on the model")


def _assert_refused(proc: subprocess.CompletedProcess, tmp_path: Path, words: str) -> None:
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: robot.model: ") and words in lines[0], lines
    assert not (tmp_path / "a.html").exists()


def _package(tmp_path: Path) -> Path:
    package = tmp_path / "pk"
    package.mkdir()
    return package


@pytest.mark.parametrize("scheme", ["model", "package", "file"])
def test_a_mesh_that_links_to_a_device_is_refused_through_every_uri_form(tmp_path, scheme):
    package = _package(tmp_path)
    (package / "zero.obj").symlink_to("/dev/zero")
    mesh = f"file://{package}/zero.obj" if scheme == "file" else f"{scheme}://pk/zero.obj"
    (tmp_path / "arm.urdf").write_text(urdf_text(mesh))
    case = write_case(tmp_path, tmp_path / "arm.urdf", {"pk": package})
    _assert_refused(_animate(tmp_path, case), tmp_path, "is not a regular file")


def test_a_mesh_that_is_a_fifo_is_refused_without_waiting(tmp_path):
    package = _package(tmp_path)
    os.mkfifo(package / "fifo.obj")
    (tmp_path / "arm.urdf").write_text(urdf_text("model://pk/fifo.obj"))
    case = write_case(tmp_path, tmp_path / "arm.urdf", {"pk": package})
    _assert_refused(_animate(tmp_path, case), tmp_path, "is not a regular file")


def _sdf_including(tmp_path: Path, included: str) -> Path:
    (tmp_path / "world.sdf").write_text(
        f'<?xml version="1.0"?><sdf version="1.9"><model name="cell"><include><uri>{included}</uri>'
        "</include></model></sdf>"
    )
    return tmp_path / "world.sdf"


def _arm_sdf(mesh: str) -> str:
    """The small arm's first link as an SDF model, with ``mesh`` as its visual."""
    return (
        '<?xml version="1.0"?><sdf version="1.9"><model name="arm"><link name="l0"><visual name="v"><geometry>'
        f"<mesh><uri>{mesh}</uri></mesh></geometry></visual></link></model></sdf>"
    )


def test_a_model_that_only_includes_one_whose_mesh_is_a_fifo_is_refused(tmp_path):
    os.mkfifo(tmp_path / "fifo.obj")
    (tmp_path / "arm.sdf").write_text(_arm_sdf("fifo.obj"))
    with pytest.raises(InputError, match=r"^robot\.model: mesh .*fifo\.obj.* is not a regular file"):
        stage_model(_sdf_including(tmp_path, "arm.sdf"), {})


def test_a_model_folder_is_included_through_its_model_config_and_staged(tmp_path):
    folder = _package(tmp_path) / "arm"
    folder.mkdir()
    (folder / "model.config").write_text("<?xml version='1.0'?><model><name>arm</name><sdf>arm.sdf</sdf></model>")
    (folder / "arm.sdf").write_text(_arm_sdf("model://pk/arm/tri.obj"))
    (folder / "tri.obj").write_bytes(TRIANGLE_OBJ)
    staged = stage_model(_sdf_including(tmp_path, "model://pk/arm"), {"pk": tmp_path / "pk"})
    copies = sorted(p for p in Path(staged.path).parent.parent.rglob("*") if p.is_file())
    assert [p.suffix for p in copies] == [".sdf", ".sdf", ".obj"]
    assert copies[-1].read_bytes() == TRIANGLE_OBJ
    assert str(tmp_path) not in "".join(p.read_text() for p in copies[:2])  # every reference points into the copy


def test_a_model_that_includes_itself_is_refused(tmp_path):
    with pytest.raises(InputError, match="includes itself"):
        stage_model(_sdf_including(tmp_path, "world.sdf"), {})


def test_a_material_or_texture_that_names_a_device_is_refused(tmp_path):
    (tmp_path / "tri.obj").write_bytes(b"mtllib tri.mtl\n" + TRIANGLE_OBJ)
    (tmp_path / "tri.mtl").write_text("newmtl m\nKd 1 1 1\nmap_Kd -s 1 1 1 /dev/zero\n")
    (tmp_path / "arm.urdf").write_text(urdf_text("tri.obj"))
    with pytest.raises(InputError, match=r"/dev/zero.* is not a regular file"):
        stage_model(tmp_path / "arm.urdf", {})
    (tmp_path / "scene.gltf").write_text('{"asset": {"version": "2.0"}, "buffers": [{"uri": "/dev/zero"}]}')
    (tmp_path / "arm.urdf").write_text(urdf_text("scene.gltf"))
    with pytest.raises(InputError, match=r"/dev/zero.* is not a regular file"):
        stage_model(tmp_path / "arm.urdf", {})


def test_an_obj_and_its_material_and_texture_are_staged_beside_each_other(tmp_path):
    (tmp_path / "textures").mkdir()
    (tmp_path / "textures" / "skin.png").write_bytes(b"\x89PNG not really")
    (tmp_path / "tri.obj").write_bytes(b"mtllib tri.mtl\n" + TRIANGLE_OBJ)
    (tmp_path / "tri.mtl").write_text("newmtl m\nmap_Kd textures/skin.png\n")
    (tmp_path / "arm.urdf").write_text(urdf_text("tri.obj"))
    staged = stage_model(tmp_path / "arm.urdf", {})
    (obj,) = Path(staged.path).parent.parent.glob("*/tri.obj")
    mtl_name = obj.read_bytes().split(b"\n")[0].split()[1].decode()
    texture = (obj.parent / mtl_name).read_text().split("map_Kd ")[1].strip()
    assert (obj.parent / texture).read_bytes() == b"\x89PNG not really"
    staged.cleanup()
    assert not Path(staged.path).exists()


def test_a_mesh_switched_between_a_file_and_a_fifo_is_either_staged_as_read_or_refused(tmp_path):
    (tmp_path / "real.obj").write_bytes(TRIANGLE_OBJ)
    os.mkfifo(tmp_path / "fifo.obj")
    (tmp_path / "arm.urdf").write_text(urdf_text("mesh.obj"))
    mesh, stop = tmp_path / "mesh.obj", threading.Event()
    mesh.symlink_to("real.obj")  # there from the start: the flips replace it, never remove it

    def flip() -> None:
        while not stop.is_set():
            for target in ("real.obj", "fifo.obj"):
                os.symlink(target, tmp_path / "next.obj")
                os.replace(tmp_path / "next.obj", mesh)

    flipper = threading.Thread(target=flip)
    flipper.start()
    outcomes = set()
    try:
        for _ in range(300):
            try:
                staged = stage_model(tmp_path / "arm.urdf", {})
            except InputError as err:
                assert "is not a regular file" in str(err), err
                outcomes.add("refused")
            else:
                (copy,) = Path(staged.path).parent.parent.glob("*/mesh.obj")
                assert copy.read_bytes() == TRIANGLE_OBJ
                outcomes.add("staged")
                staged.cleanup()
    finally:
        stop.set()
        flipper.join()
    assert outcomes <= {"refused", "staged"} and outcomes


def test_a_model_of_more_links_than_the_limit_is_refused_before_drake_parses_it(tmp_path):
    extra = "".join(f'<link name="x{i}"/>' for i in range(MAX_LINKS))
    (tmp_path / "arm.urdf").write_text(urdf_text(links_extra=extra))
    with pytest.raises(InputError, match=f"more than {MAX_LINKS} links"):
        PlantKinematics(tmp_path / "arm.urdf", "l6", "l0")


def test_a_kinematic_loop_is_one_line(tmp_path):
    loop = (
        '<joint name="loop" type="revolute"><parent link="l2"/><child link="l6"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" velocity="1" effort="1"/></joint>'
    )
    (tmp_path / "arm.urdf").write_text(urdf_text(joints_extra=loop))
    with pytest.raises(InputError, match=r"^robot\.model: "):
        PlantKinematics(tmp_path / "arm.urdf", "l6", "l0")


def test_a_frame_name_that_two_models_share_is_one_line(tmp_path):
    (tmp_path / "arm.urdf").write_text(urdf_text())
    (tmp_path / "two.sdf").write_text(
        '<?xml version="1.0"?><sdf version="1.9"><world name="w">'
        "<include><uri>arm.urdf</uri><name>a</name></include><include><uri>arm.urdf</uri><name>b</name>"
        "</include></world></sdf>"
    )
    with pytest.raises(InputError, match=r"^robot\.(base_frame|end_effector_frame|model): "):
        PlantKinematics(tmp_path / "two.sdf", "l6", "l0")


@pytest.mark.parametrize("origin", ["nan 0 0.2", "0 inf 0", "0 0 x"])
def test_a_pose_that_is_not_finite_numbers_is_one_line(tmp_path, origin):
    (tmp_path / "arm.urdf").write_text(urdf_text(origin=origin))
    with pytest.raises(InputError, match=r"^robot\.model: 'arm\.urdf': <origin> xyz .* is not finite numbers"):
        PlantKinematics(tmp_path / "arm.urdf", "l6", "l0")


def test_limits_of_the_largest_doubles_read_as_wide_ranges(tmp_path):
    text = urdf_text().replace('lower="-3" upper="3"', 'lower="-1e308" upper="1e308"')
    (tmp_path / "arm.urdf").write_text(text)
    model = PlantKinematics(tmp_path / "arm.urdf", "l6", "l0")
    assert model.kinematics_source == "compiled serial chain"
    np.testing.assert_array_equal(model.upper_limits_rad, np.full(6, 1e308))


def test_the_staged_model_has_the_kinematics_of_the_original(tmp_path):
    (tmp_path / "tri.obj").write_bytes(TRIANGLE_OBJ)
    (tmp_path / "arm.urdf").write_text(urdf_text("tri.obj"))
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(tmp_path / "arm.urdf"))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("l0"))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    q = np.array([0.3, -0.2, 0.5, 1.0, -0.7, 0.4])
    plant.SetPositions(context, q)
    X = plant.CalcRelativeTransform(context, plant.GetFrameByName("l0"), plant.GetFrameByName("l6"))
    p, R, _ = PlantKinematics(tmp_path / "arm.urdf", "l6", "l0").pose_and_jacobian(q)
    np.testing.assert_allclose(p, X.translation(), atol=1e-12)
    np.testing.assert_allclose(R, X.rotation().matrix(), atol=1e-12)


def test_the_command_line_guide_states_the_limits_the_code_applies():
    from irb_drake.model import model_files as m

    text = " ".join((Path(__file__).parents[2] / "docs" / "cli.md").read_text().split())
    for phrase in (
        f"at most {m.MAX_INCLUDE_DEPTH} levels deep",
        f"at most {m.MAX_MODEL_BYTES >> 20} MiB for a model file and {m.MAX_MESH_BYTES >> 20} MiB for a mesh",
        f"at most {m.MAX_STAGED_FILES:,} files and {m.MAX_STAGED_BYTES >> 30} GiB in all",
        f"at most {m.MAX_LINKS:,} links and {m.MAX_JOINTS:,} joints in all",
    ):
        assert phrase in text, phrase
