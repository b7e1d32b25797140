"""The repository as a user meets it: the README's code runs, CI runs the README's command, nothing points outside."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from irb_drake.io.cases import case_from_dict, load_case_file

from .test_cases import GOOD

REPO = Path(__file__).resolve().parent.parent
README = (REPO / "README.md").read_text()


def fenced_blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", text, flags=re.S | re.M)


def tracked_text_files() -> list[Path]:
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout
    files = []
    for name in listed.decode().split("\0"):
        path = REPO / name
        if name and path.is_file():
            data = path.read_bytes()
            if b"\0" not in data[:8192]:
                files.append(path)
    return files


@pytest.mark.parametrize("index", range(len(fenced_blocks(README, "python"))))
def test_every_python_block_of_the_readme_runs_as_written(tmp_path, index):
    code = fenced_blocks(README, "python")[index]
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr


def test_the_readme_has_python_blocks_to_run():
    assert len(fenced_blocks(README, "python")) >= 1


def test_the_readme_case_file_is_valid_and_is_the_documented_example(tmp_path):
    block = fenced_blocks(README, "toml")[0]
    path = tmp_path / "readme.toml"
    path.write_text(block)
    assert load_case_file(path) == case_from_dict(GOOD)


def test_the_readme_robot_case_runs_from_the_command_line(tmp_path, capsys):
    import json
    from importlib.metadata import distribution

    from irb_drake.cli import main

    share = distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data")
    block = fenced_blocks(README, "toml")[1]
    path = tmp_path / "ur5.toml"
    path.write_text(block.replace("SHARE", str(share)))
    assert main(["run", str(path), "--out", str(tmp_path / "run")]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["joint_names"][0] == "shoulder_pan_joint" and len(summary["joint_names"]) == 6
    assert summary["target_reachable"] is None and summary["final_translation_error_m"] < 1e-3
    assert "ur5-line: 84 steps of 12 ms" in capsys.readouterr().out
    assert summary["target_unreachable_reason"] == "no closed-form inverse kinematics for ur5_robot"


def test_the_readme_leads_with_the_two_commands_and_ci_runs_the_test_command():
    first = fenced_blocks(README, "bash")[0].strip().splitlines()
    assert len(first) == 2
    main_job, tests = (line.split("  #")[0].strip() for line in first)
    assert main_job.startswith("pip install -e . && irb-drake run ")
    ci = (REPO / ".ci" / "run").read_text().strip().splitlines()
    assert ci[-1].strip() == tests
    assert shlex.split(tests)[-1] == "pytest"


#: How a tracked file could name a place outside the repository.
_OUTSIDE = [
    re.compile(r"\bshared/"),  # the project's notes beside the repository
    re.compile(r"paper-notes"),
    re.compile(r"\.library\b"),
    re.compile(r"(?<![\w.])/(?:work|root|home)/"),  # absolute paths of a machine
]
_RELATIVE = re.compile(r"(?<![\w/.])((?:\.\./)+[\w.\-/]*)")


def test_no_tracked_file_refers_to_a_path_outside_the_repository():
    offenders = []
    for path in tracked_text_files():
        if path == Path(__file__):  # the patterns themselves
            continue
        text = path.read_text(errors="replace")
        for pattern in _OUTSIDE:
            for match in pattern.finditer(text):
                offenders.append(f"{path.relative_to(REPO)}: {match.group(0)!r}")
        for match in _RELATIVE.finditer(text):
            target = os.path.normpath(path.parent / match.group(1))
            if not target.startswith(str(REPO) + os.sep):
                offenders.append(f"{path.relative_to(REPO)}: {match.group(1)!r}")
    assert offenders == []


def test_the_path_check_catches_what_it_looks_for(tmp_path):
    caught = [
        bool(p.search(text))
        for p, text in zip(
            _OUTSIDE, ["see shared/x.md", "paper-notes.md", "../.library/x", "at /work/main/x"], strict=True
        )
    ]
    assert all(caught)
    assert _RELATIVE.search("open ../../outside.md").group(1) == "../../outside.md"


def _build_with(env_changes: dict[str, str], tmp_path: Path) -> subprocess.CompletedProcess:
    """``python setup.py build_ext`` on a copy of the repository's build files, with ``env_changes``."""
    import shutil

    for name in ("setup.py", "pyproject.toml", "README.md"):
        shutil.copy(REPO / name, tmp_path / name)
    shutil.copytree(REPO / "irb_drake", tmp_path / "irb_drake", ignore=shutil.ignore_patterns("*.so", "*.c"))
    env = {**os.environ, **env_changes}
    command = [sys.executable, "setup.py", "build_ext", "--inplace"]
    return subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)


def test_a_build_without_a_c_compiler_says_so_in_one_line(tmp_path):
    done = _build_with({"CC": str(tmp_path / "no-such-compiler")}, tmp_path)
    assert done.returncode != 0
    assert done.stderr.strip().splitlines()[-1] == (
        f"error: building irb-drake needs a C compiler: '{tmp_path / 'no-such-compiler'}' is not on PATH "
        "(on Debian: apt-get install gcc)"
    )
    assert not list((tmp_path / "irb_drake").rglob("*.so"))  # nothing was built


#: Modules the package imports that are not distributions of its own name: the distribution that provides each,
#: or None for an optional one the package works without (it says so where it is missing).
PROVIDED_BY = {"pydrake": "drake", "distributed": "dask", "PyKDL": None}


def undeclared_imports(package: Path, dependencies: list[str]) -> list[str]:
    """The third-party modules that ``package``'s files import and no runtime dependency provides."""
    import ast

    declared = {re.split(r"[\[<>=;!~ ]", d, maxsplit=1)[0].lower() for d in dependencies}
    missing = set()
    for path in package.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                modules = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                modules = [node.module]
            else:
                continue
            for top in (m.split(".")[0] for m in modules):
                if top in sys.stdlib_module_names or top == package.name:
                    continue
                distribution = PROVIDED_BY.get(top, top)
                if distribution is not None and distribution.lower() not in declared:
                    missing.add(f"{top} (imported by {path.relative_to(package.parent)})")
    return sorted(missing)


def test_every_module_the_package_imports_comes_with_its_install():
    """An installed package (a wheel, without the test tools) has what its commands import: ``irb-drake bench``
    once imported ``cython``, which only the test extra brought."""
    import tomllib

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert undeclared_imports(REPO / "irb_drake", project["dependencies"]) == []
    assert undeclared_imports(REPO / "irb_drake", [d for d in project["dependencies"] if "cython" not in d]) != []
