"""Output places: ``--force`` replaces only what the tool wrote, and the check and the replacement are one
step.  The decoys stand in for a checkout's ``.git``, ``docs/``, ``/etc``: no real one is ever touched.
"""

from __future__ import annotations

import os
import stat
import subprocess
from pathlib import Path

import pytest

import irb_drake.montecarlo.execution
import irb_drake.montecarlo.study
import irb_drake.sim.simulation
from irb_drake.cli import main
from irb_drake.errors import InputError
from irb_drake.io.output_marker import MARKER
from irb_drake.io.outputs import check_output_dir, write_tree

REPO = Path(__file__).resolve().parents[2]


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
    "study": ["study", "--runs", "6", "--chunk-size", "2", "--diagram-every", "0", "--no-progress"],
}


@pytest.fixture
def no_simulation(monkeypatch):
    def simulated(*args, **kwargs):
        raise AssertionError("simulated before the output place was checked")

    monkeypatch.setattr(irb_drake.sim.simulation, "run_case", simulated)
    monkeypatch.setattr(irb_drake.montecarlo.study, "run_chunks", simulated)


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
    assert marker["contents"] == ["log.npz", "run.png", "summary.json"] and marker["version"]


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
    assert sorted(p.name for p in (tmp_path / "x").iterdir()) == [".irb-drake", "log.npz", "run.png", "summary.json"]


def test_outputs_honour_the_umask(tmp_path, capsys):
    previous = os.umask(0o022)
    try:
        assert main(["run", "traj2-a", "--out", str(tmp_path / "o")]) == 0
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "o").stat().st_mode) == 0o755
    assert {stat.S_IMODE(p.stat().st_mode) for p in (tmp_path / "o").iterdir()} == {0o644}


def _users_folder(out: Path) -> None:
    out.mkdir()
    (out / "precious.txt").write_text("x")


def test_an_interrupt_while_the_old_place_is_checked_puts_the_users_folder_back(tmp_path, monkeypatch):
    """The old place is moved aside to be checked; a Ctrl-C during the check (a big folder) left it aside, and the
    cleanup removed it: a folder of the user's that appeared at ``--out`` after the first check was lost."""
    import irb_drake.io.outputs as outputs

    out = tmp_path / "out"

    def interrupted(directory):
        raise KeyboardInterrupt

    def write(path):
        _users_folder(out)  # appears after the first check, while the tree is written
        path.write_text("new")

    monkeypatch.setattr(outputs, "replaceable_reason", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_tree(out, {"result.txt": write}, replace=True)
    assert snapshot(tmp_path) == {"out": "dir", "out/precious.txt": b"x"}


def test_a_folder_that_cannot_go_back_is_kept_aside_and_named(tmp_path, monkeypatch):
    """The old place is not the tool's and, while it was checked, another folder took its name: it cannot be put
    back, and the cleanup removed it.  Now it is kept beside, and the line says where."""
    import irb_drake.io.outputs as outputs

    out = tmp_path / "out"

    def another_appears(directory):
        _users_folder(out)
        return "it holds 'precious.txt', which the tool did not write"

    monkeypatch.setattr(outputs, "replaceable_reason", another_appears)
    with pytest.raises(InputError) as refused:
        write_tree(out, {"result.txt": lambda path: (_users_folder(out), path.write_text("new"))}, replace=True)
    kept = [p for p in tmp_path.rglob("precious.txt") if p.parent != out]
    assert len(kept) == 1 and kept[0].read_text() == "x"
    assert f"the old one is kept at '{kept[0].parent}'" in str(refused.value)
