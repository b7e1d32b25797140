"""The wheel: built from the compiled engine, repaired to a manylinux wheel, installed where no C compiler is on
PATH, it runs a case and the bench, and it ships no generated C."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _source_tree(target: Path) -> Path:
    """The tracked files, with the engine this checkout built (its C and modules, their times kept): a build
    from it compiles nothing."""
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, check=True).stdout.decode()
    # the modules, the generated layout.pxd and the engine's joined source and C, their times kept
    built = [p.relative_to(REPO) for p in (REPO / "irb_drake").rglob("*") if p.suffix in (".so", ".pxd")]
    built += [p.relative_to(REPO) for p in (REPO / "build" / "engine").rglob("*") if p.is_file()]
    for relative in [Path(name) for name in listed.split("\0") if name] + built:
        if (REPO / relative).is_file():
            (target / relative).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / relative, target / relative)
    return target


@pytest.mark.slow
def test_the_wheel_installs_and_runs_without_a_compiler(tmp_path):
    source = _source_tree(tmp_path / "source")
    dist, repaired = tmp_path / "dist", tmp_path / "wheelhouse"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", str(source), "--no-deps", "--no-build-isolation", "-w", str(dist)], check=True)
    (wheel,) = dist.glob("*.whl")
    subprocess.run(
        [sys.executable, "-m", "auditwheel", "repair", str(wheel), "-w", str(repaired)], check=True, capture_output=True
    )
    (manylinux,) = repaired.glob("*.whl")
    assert "manylinux" in manylinux.name
    names = zipfile.ZipFile(manylinux).namelist()
    assert not [n for n in names if n.endswith(".c")]
    engine = {n.split(".")[0] for n in names if n.endswith(".so")}
    assert engine == {"irb_drake/_engine", "irb_drake/_study_engine", "irb_drake/_cython_shared"}
    assert "irb_drake/py.typed" in names and "irb_drake/_engine_build.py" in names
    assert "irb_drake/io/templates/robustness.md" in names

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    # the dependencies from this environment (Drake, numpy...), after the venv's own packages: a path in a .pth
    # file, so that this environment's own install of the package (its editable finder's .pth) is not read
    here = {sysconfig.get_paths()[key] for key in ("purelib", "platlib")}
    (site_packages,) = (venv / "lib").glob("python3*/site-packages")
    (site_packages / "dependencies.pth").write_text("\n".join(sorted(here)) + "\n")
    subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "-q", "install", "--no-deps", "--no-index", str(manylinux)],
        check=True,
    )
    env = {k: v for k, v in os.environ.items() if k not in ("CC", "PYTHONPATH")}
    env["PATH"] = str(venv / "bin")  # no gcc, no cc
    assert shutil.which("gcc", path=env["PATH"]) is None and shutil.which("cc", path=env["PATH"]) is None

    def run(*command: str) -> str:
        done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
        return done.stdout

    where = run(str(venv / "bin" / "python"), "-c", "import irb_drake.control.cycle as c; print(c.__file__)")
    assert where.startswith(str(venv)) and where.strip().endswith(".so")
    assert "target not reached" in run(str(venv / "bin" / "irb-drake"), "run", "traj1-wdls", "--out", "r")
    assert "cycle: ours" in run(str(venv / "bin" / "irb-drake"), "bench", "--quick")
