"""Nothing lost, nothing mixed: ``--force`` replaces only what the tool wrote, the check and the replacement are one
step, studies on one scheduler keep their own results, and a study folder is the study and nothing else.

Each test here failed on the code before these rules (the issue "Nothing lost, nothing mixed").  The decoys stand
in for the places the issue names (a checkout's ``.git``, ``docs/``, ``/etc``): no real one is ever touched.
"""

from __future__ import annotations

import os
import signal
import socket
import stat
import subprocess
import sys
import threading
import time
from http.server import HTTPServer, SimpleHTTPRequestHandler
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import irb_drake.montecarlo.execution
import irb_drake.sim.simulation
from irb_drake.cli import main
from irb_drake.errors import InputError
from irb_drake.io.outputs import MARKER, check_output_dir, write_tree
from irb_drake.montecarlo.cli_options import DEFAULT_PARAMETERS
from irb_drake.montecarlo.dataset import StudySpec, chunk_path, completed_chunks, read_results, read_runs, runs_path
from irb_drake.montecarlo.execution import run_chunks
from irb_drake.montecarlo.study import prepare_out_dir, run_study

REPO = Path(__file__).resolve().parent.parent
STUDY = ["study", "--runs", "6", "--chunk-size", "2", "--diagram-every", "0", "--no-progress"]


def snapshot(root: Path) -> dict[str, object]:
    """Every entry under ``root``: a file's bytes, a link's target, "dir" for a folder."""
    entries: dict[str, object] = {}
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            path = Path(folder) / name
            relative = str(path.relative_to(root))
            if path.is_symlink():
                entries[relative] = ("link", os.readlink(path))
            elif path.is_dir():
                entries[relative] = "dir"
            else:
                entries[relative] = path.read_bytes()
    return entries


def decoy(tmp_path: Path, kind: str) -> Path:
    """A place that is not the tool's, shaped like one the issue names."""
    place = tmp_path / kind
    if kind == "checkout .git":
        subprocess.run(["git", "init", "-q", str(tmp_path / "checkout")], check=True)
        return tmp_path / "checkout" / ".git"
    if kind == "docs":
        place.mkdir()
        for name in ("method.md", "results.md"):
            (place / name).write_bytes((REPO / "docs" / name).read_bytes())
        return place
    if kind == "etc-like":
        (place / "ssh").mkdir(parents=True)
        (place / "passwd").write_text("root:x:0:0:root:/root:/bin/bash\n")
        (place / "ssh" / "sshd_config").write_text("PermitRootLogin no\n")
        return place
    if kind == "nested checkout":
        subprocess.run(["git", "init", "-q", str(place / "project")], check=True)
        return place
    if kind == "user files":
        place.mkdir()
        (place / "precious.txt").write_text("mine")
        return place
    if kind == "an output with a user's file added":
        write_tree(place, {"summary.json": lambda p: p.write_text("{}")})
        (place / "notes.txt").write_text("mine")
        return place
    if kind == "an output with a link in it":
        write_tree(place, {"summary.json": lambda p: p.write_text("{}")})
        (place / "log.npz").symlink_to(tmp_path)
        return place
    if kind == "a forged marker":
        place.mkdir()
        (place / MARKER).write_text("not json")
        (place / "summary.json").write_text("mine")
        return place
    raise AssertionError(kind)


DECOYS = [
    "checkout .git",
    "docs",
    "etc-like",
    "nested checkout",
    "user files",
    "an output with a user's file added",
    "an output with a link in it",
    "a forged marker",
]
COMMANDS = {
    "run": ["run", "traj2-a"],
    "reproduce": ["reproduce"],
    "diagram": ["diagram"],
    "study": STUDY,
}


@pytest.fixture
def no_simulation(monkeypatch):
    def simulated(*args, **kwargs):
        raise AssertionError("simulated before the output place was checked")

    monkeypatch.setattr(irb_drake.sim.simulation, "run_case", simulated)
    monkeypatch.setattr(irb_drake.montecarlo.study, "run_chunks", simulated)


# --- 1. --force replaces only what the tool wrote ------------------------------------------------------


@pytest.mark.parametrize("command", list(COMMANDS))
@pytest.mark.parametrize("kind", DECOYS)
def test_force_refuses_every_place_the_tool_did_not_write(tmp_path, capsys, no_simulation, command, kind):
    place = decoy(tmp_path, kind)
    before = snapshot(tmp_path)
    assert main([*COMMANDS[command], "--out", str(place), "--force"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --out: ") and "is not an irb-drake output" in err[0], err
    assert err[0].endswith("remove it yourself or choose another --out"), err
    assert snapshot(tmp_path) == before


def test_the_check_refuses_a_system_folder_shaped_decoy_and_names_what_is_not_the_tools(tmp_path):
    place = decoy(tmp_path, "etc-like")
    with pytest.raises(InputError, match=r"no \.irb-drake marker"):
        check_output_dir("--out", place, force=True)
    write_tree(tmp_path / "ours", {"a/b.txt": lambda p: p.write_text("x")})
    check_output_dir("--out", tmp_path / "ours", force=True)  # the tool's own: accepted
    (tmp_path / "ours" / "a" / "c.txt").write_text("mine")
    with pytest.raises(InputError, match=r"it holds 'a/c\.txt', which the tool did not write"):
        check_output_dir("--out", tmp_path / "ours", force=True)


def test_every_output_directory_carries_its_marker_with_the_command_and_the_files(tmp_path, capsys):
    import json

    out = tmp_path / "o"
    assert main(["run", "traj2-a", "--out", str(out)]) == 0
    marker = json.loads((out / MARKER).read_text())
    assert marker["tool"] == "irb-drake" and marker["command"] == f"irb-drake run traj2-a --out {out}"
    assert marker["contents"] == ["log.npz", "summary.json"] and marker["version"]


# --- 2. the check and the replacement are one step -----------------------------------------------------


def _during_the_run(monkeypatch, action):
    """Run ``action`` while ``irb-drake run`` simulates (after its places were checked)."""
    real = irb_drake.sim.simulation.run_case

    def run_case(case, **kwargs):
        result = real(case, **kwargs)
        action()
        return result

    monkeypatch.setattr(irb_drake.sim.simulation, "run_case", run_case)


@pytest.mark.parametrize("force", [False, True])
def test_a_folder_that_appears_at_out_during_a_run_is_left_as_it_is(tmp_path, capsys, monkeypatch, force):
    out = tmp_path / "out"

    def user_writes():
        out.mkdir()
        (out / "precious.txt").write_text("x")

    _during_the_run(monkeypatch, user_writes)
    assert main(["run", "traj2-a", "--out", str(out), *(["--force"] if force else [])]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "changed while this command ran" in err[0] and "is not written" in err[0], err
    assert snapshot(tmp_path) == {"out": "dir", "out/precious.txt": b"x"}


def test_of_two_runs_aimed_at_one_new_place_the_second_to_finish_is_refused(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    other = []

    def another_run_finishes_first():
        monkeypatch.undo()  # the other run simulates without this hook
        other.append(main(["run", "traj2-b", "--out", str(out)]))

    _during_the_run(monkeypatch, another_run_finishes_first)
    assert main(["run", "traj2-a", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert other == [0] and captured.out.count("wrote ") == 1
    assert "another run wrote it meanwhile, and --force was not given" in captured.err
    assert '"case": "traj2-b"' in (out / "summary.json").read_text()  # the first result, whole, not merged
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_path_through_a_missing_folder_and_dot_dot_is_resolved_before_any_work(tmp_path, capsys):
    (tmp_path / "x").mkdir()
    assert main(["run", "traj2-a", "--out", str(tmp_path / "x" / "sub" / ".."), "--force"]) == 0
    assert sorted(p.name for p in (tmp_path / "x").iterdir()) == [".irb-drake", "log.npz", "summary.json"]


def test_outputs_honour_the_umask(tmp_path, capsys):
    previous = os.umask(0o022)
    try:
        assert main(["run", "traj2-a", "--out", str(tmp_path / "o")]) == 0
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "o").stat().st_mode) == 0o755
    assert {stat.S_IMODE(p.stat().st_mode) for p in (tmp_path / "o").iterdir()} == {0o644}


# --- a study's folder ------------------------------------------------------------------------------------


def test_study_force_keeps_the_old_study_until_the_new_one_is_complete(tmp_path, study_folder, capsys):
    out = study_folder
    old = snapshot(out)
    spec = StudySpec(
        seed=1, runs=6, chunk_size=2, parameters=DEFAULT_PARAMETERS, batch_schemes=("dls",), diagram_every=0
    )
    place = prepare_out_dir(out, spec, resume=False, force=True, owned=False)

    def interrupt(chunk, client):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(spec, place, machine={"cpu": "x", "cores": 1}, progress=False, on_chunk=interrupt)
    assert snapshot(out) == old and sorted(p.name for p in tmp_path.iterdir()) == ["s"]
    place = prepare_out_dir(out, spec, resume=False, force=True, owned=False)
    run_study(spec, place, machine={"cpu": "x", "cores": 1}, progress=False)
    assert read_results(out)["study_seed"].to_pylist() == [1] * 6
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]


@pytest.fixture(scope="module")
def finished_study(tmp_path_factory) -> Path:
    """A finished study of :data:`STUDY`, made once for the module's tests, which work on copies of it."""
    out = tmp_path_factory.mktemp("study") / "s"
    assert main([*STUDY, "--out", str(out)]) == 0
    return out


@pytest.fixture
def study_folder(tmp_path, finished_study) -> Path:
    """A copy of :func:`finished_study` of this test's own."""
    import shutil

    return Path(shutil.copytree(finished_study, tmp_path / "s"))


@pytest.mark.parametrize(
    "name",
    [
        "chunk-000099.parquet",
        "scheme=dls/000000/chunk-000099.parquet",
        "scheme=dls/000000/chunk-abc.parquet",
        "scheme=other/000000/chunk-000000.parquet",
        "scheme=dls/notes.txt",
        "notes.txt",
    ],
)
def test_resume_refuses_files_that_are_not_the_studys_chunks(study_folder, capsys, name):
    out = study_folder
    (out / "results.parquet" / name).parent.mkdir(parents=True, exist_ok=True)
    (out / "results.parquet" / name).write_bytes(chunk_path(out, 0, "dls").read_bytes())
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --resume: ") and "which is not a file of this study" in err[0]
    assert "remove it" in err[0]


def test_resume_runs_a_corrupt_or_wrong_chunk_again_and_removes_temporary_files(study_folder, capsys):
    out = study_folder
    whole = read_results(out)
    chunk_path(out, 0, "dls").write_bytes(b"PAR1 not a parquet file")
    table = pq.read_table(chunk_path(out, 1, "dls"))
    pq.write_table(table.slice(0, 1), chunk_path(out, 1, "dls"))  # a readable chunk with rows missing
    temporary = chunk_path(out, 2, "dls").parent / ".chunk-000002.k3x9a1b2.tmp.parquet"
    temporary.write_bytes(b"half")
    runs = read_runs(out)
    runs_path(out, 2).write_bytes(b"PAR1 not a parquet file")  # the runs' own table
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("note: results.parquet/scheme=dls/000000/chunk-000000.parquet cannot be read")
    assert err[0].endswith("it is run again")
    second = "results.parquet/scheme=dls/000000/chunk-000001.parquet"
    assert err[1] == f"note: {second} has 1 rows, not {table.num_rows}: it is run again"
    assert err[2].startswith("note: runs.parquet/000000/chunk-000002.parquet cannot be read")
    assert err[3] == "note: removed 1 unfinished chunk file of an interrupted run"
    assert not temporary.exists() and read_results(out).equals(whole) and read_runs(out).equals(runs)


def test_resume_removes_an_unfinished_common_metadata_file(study_folder, capsys):
    """Fails before the fix: the temporary of ``_common_metadata`` was refused as a file of the user's."""
    out = study_folder
    temporary = out / "results.parquet" / "._common_metadata.k3x9a1b2.tmp"
    temporary.write_bytes(b"half")
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 0
    assert "note: removed an unfinished _common_metadata of an interrupted run" in capsys.readouterr().err
    assert not temporary.exists() and (out / "results.parquet" / "_common_metadata").is_file()


@pytest.mark.parametrize(
    ("file", "text"),
    [("study.json", "[]"), ("study.json", '{"schema_version": 2}'), ("executions.json", "{")],
)
def test_bad_manifests_are_one_line_and_exit_2(study_folder, capsys, file, text):
    out = study_folder
    (out / file).write_text(text)
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --resume: "), err


def test_a_manifest_with_an_unknown_parameter_is_one_line(study_folder, capsys):
    import json

    out = study_folder
    data = json.loads((out / "study.json").read_text())
    data["parameters"]["colour"] = "red"
    (out / "study.json").write_text(json.dumps(data))
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 2
    assert capsys.readouterr().err.startswith("error: --resume: ")


def test_a_study_of_ten_billion_chunks_starts_without_listing_them(tmp_path):
    spec = StudySpec(
        seed=0, runs=10**10, chunk_size=1, parameters=DEFAULT_PARAMETERS, batch_schemes=("dls",), diagram_every=0
    )
    seen = []

    def stop_after_two(chunk, client):
        seen.append(chunk)
        if len(seen) == 2:
            raise KeyboardInterrupt

    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_chunks(spec, tmp_path / "s", progress=False, on_chunk=stop_after_two)
    # chunks run side by side, one per core, in order, and finish in any order: the first two to finish are among the
    # first that started, and those under way at the interrupt are recorded too (listing 10^10 would take hours)
    assert len(seen) >= 2 and len(set(seen)) == len(seen) and set(seen) <= set(range(2 + os.cpu_count()))
    assert time.monotonic() - start < 120
    assert completed_chunks(tmp_path / "s", spec) == set(seen)


# --- 3. two studies on one scheduler ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def scheduler():
    """A Dask scheduler on the loopback address with one worker thread, in this process."""
    from distributed import LocalCluster

    cluster = LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    )
    yield cluster
    cluster.close()


def test_two_studies_with_one_seed_on_one_scheduler_keep_their_own_results(tmp_path, capsys, scheduler, monkeypatch):
    address = scheduler.scheduler_address
    options = [
        "study",
        "--runs",
        "4",
        "--chunk-size",
        "2",
        "--diagram-every",
        "0",
        "--no-progress",
        "--scheduler",
        address,
        "--seed",
        "3",
    ]
    ran = []
    real = irb_drake.montecarlo.execution.record_chunk

    def second_study_while_the_first_holds_its_results(out_dir, chunk, files):
        if not ran:  # the first study's first chunk: its futures are still held on the scheduler
            ran.append(None)
            ran[0] = main([*options, "--epsilon", "0.08", "--out", str(tmp_path / "b")])
        return real(out_dir, chunk, files)

    monkeypatch.setattr(irb_drake.montecarlo.execution, "record_chunk", second_study_while_the_first_holds_its_results)
    assert main([*options, "--epsilon", "0.04", "--out", str(tmp_path / "a")]) == 0
    assert ran == [0]
    assert set(read_results(tmp_path / "a")["epsilon"].to_pylist()) == {0.04}
    assert set(read_results(tmp_path / "b")["epsilon"].to_pylist()) == {0.08}


def test_a_scheduler_lost_mid_study_is_one_line_with_its_exit_code_and_resume_continues(tmp_path, capsys, monkeypatch):
    from distributed import LocalCluster

    cluster = LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    )
    out = tmp_path / "s"
    real = irb_drake.montecarlo.execution.record_chunk

    def lose_the_scheduler_after_the_first_chunk(out_dir, chunk, files):
        real(out_dir, chunk, files)
        if len(completed_chunks(out_dir)) == 1:
            cluster.close()

    monkeypatch.setattr(irb_drake.montecarlo.execution, "record_chunk", lose_the_scheduler_after_the_first_chunk)
    options = ["study", "--runs", "40", "--chunk-size", "2", "--diagram-every", "0", "--no-progress"]
    # the client gives up on the closed scheduler after --connect-timeout: a short one keeps the test short
    code = main([*options, "--scheduler", cluster.scheduler_address, "--connect-timeout", "1", "--out", str(out)])
    err = capsys.readouterr().err.splitlines()
    assert code == 3 and len(err) == 1, err
    assert err[0].startswith("error: --scheduler: lost the Dask scheduler at ") and "--resume" in err[0], err
    assert len(completed_chunks(out)) >= 1
    monkeypatch.undo()
    assert main([*options, "--out", str(out), "--resume"]) == 0
    assert len(completed_chunks(out)) == 20


# --- 5. a scheduler that is not one ----------------------------------------------------------------------


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


class _Silent(threading.Thread):
    """A TCP listener on the loopback address that accepts and never answers."""

    def __init__(self):
        super().__init__(daemon=True)
        self.socket = socket.create_server(("127.0.0.1", 0))
        self.port = self.socket.getsockname()[1]
        self.accepted = []

    def run(self):
        while True:
            try:
                self.accepted.append(self.socket.accept()[0])
            except OSError:
                return


@pytest.mark.parametrize("server", ["silent", "http"])
def test_a_listener_that_is_not_dask_gives_up_within_the_connect_timeout_and_leaves_nothing(tmp_path, capsys, server):
    if server == "silent":
        listener = _Silent()
        listener.start()
        port, stop = listener.port, listener.socket.close
    else:
        http = HTTPServer(("127.0.0.1", 0), _QuietHandler)
        threading.Thread(target=http.serve_forever, daemon=True).start()
        port, stop = http.server_address[1], http.shutdown
    try:
        start = time.monotonic()
        out = tmp_path / "s"
        args = [*STUDY, "--scheduler", f"tcp://127.0.0.1:{port}", "--connect-timeout", "1", "--out", str(out)]
        assert main(args) == 2
        elapsed = time.monotonic() - start
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith("error: --scheduler: no Dask scheduler answered at "), err
        assert elapsed < 6 and list(tmp_path.iterdir()) == []  # a failed start leaves nothing
        assert main(args) == 2 and "exists" not in capsys.readouterr().err  # the same command is not refused
    finally:
        stop()


# --- 6. robot tables and models --------------------------------------------------------------------------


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


# --- 7. the viewer's host --------------------------------------------------------------------------------


def _teleop(host: str) -> subprocess.Popen:
    from .conftest import free_port

    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "irb_drake.cli",
            "teleop",
            "--duration",
            "30",
            "--host",
            host,
            "--port",
            str(free_port()),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_an_empty_host_is_refused(capsys):
    assert main(["teleop", "--host", "", "--duration", "0.1"]) == 2
    assert capsys.readouterr().err.startswith("error: --host: must not be empty")


@pytest.mark.parametrize(("host", "url"), [("::1", "http://[::1]:"), ("0.0.0.0", "http://localhost:")])
def test_the_viewers_address_is_printed_right_and_every_interface_is_warned_of(host, url):
    proc = _teleop(host)
    try:
        line = ""
        deadline = time.monotonic() + 60
        while not line.startswith("teleop: open") and time.monotonic() < deadline and proc.poll() is None:
            line = proc.stdout.readline()
        assert url in line, (line, proc.poll())
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    warned = [x for x in err.splitlines() if x.startswith("warning: --host:")]
    assert len(warned) == (host != "::1"), err
    assert all("no authentication" in x for x in warned)


# --- 8. smaller ------------------------------------------------------------------------------------------


def test_integer_parameters_are_stored_as_floats():
    from irb_drake.io.parameters import IKParameters

    p = IKParameters(epsilon=1, feedback_gain=12)
    assert type(p.epsilon) is float and type(p.feedback_gain) is float


def test_mypy_with_the_projects_settings_reports_code_after_a_return(tmp_path):
    (tmp_path / "dead.py").write_text("def f(x: int) -> int:\n    return x\n    print(x)\n")
    checked = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(REPO / "pyproject.toml"), str(tmp_path / "dead.py")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert "dead.py:3: error: Statement is unreachable" in checked.stdout, checked.stdout


def test_log_mat_has_the_joint_names(tmp_path):
    from scipy.io import loadmat

    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.io.run_files import write_run
    from irb_drake.sim.simulation import run_case

    write_run(run_case(BUILTIN_CASES["traj2-a"].replace(duration=0.4)), tmp_path / "r", formats=("mat",))
    names = loadmat(tmp_path / "r" / "log.mat")["joint_names"]
    assert [str(np.squeeze(x)) for x in np.ravel(names)] == [f"joint_{j}" for j in range(1, 7)]


def test_the_main_commands_summary_says_what_the_paper_reports_for_the_case(tmp_path, capsys):
    from irb_drake.studies.paper_report import PAPER

    assert main(["run", "traj1-wdls", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    expected = PAPER["traj1-wdls"]
    assert f"expected: the paper reports {expected['e_t']:g} m and {expected['e_o']:g} rad for this case" in out


def test_a_run_on_a_terminal_shows_its_progress_and_stays_interruptible(monkeypatch):
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.sim.simulation import run_case

    calls = []
    result = run_case(BUILTIN_CASES["traj2-a"], progress=lambda t, end: calls.append((t, end)))
    assert [round(t, 6) for t, _ in calls] == [0.25, 0.5, 0.75, 1.0] and {round(e, 6) for _, e in calls} == {1.014}
    np.testing.assert_array_equal(result.logs["q"], run_case(BUILTIN_CASES["traj2-a"]).logs["q"])

    def interrupt(t, end):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_case(BUILTIN_CASES["traj2-a"], progress=interrupt)
