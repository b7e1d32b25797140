"""The layers of the package, checked from its imports by import-linter (contracts in pyproject.toml)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def lint(config: Path | None = None) -> subprocess.CompletedProcess:
    args = [str(LINT_IMPORTS), "--no-cache"] + (["--config", str(config)] if config else [])
    return subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=300)


def test_the_import_contracts_hold():
    proc = lint()
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Contracts: 2 kept, 0 broken." in proc.stdout


def test_a_broken_contract_is_reported(tmp_path):
    """The check can fail: the LeafSystems do import pydrake, so forbidding it there is broken."""
    config = tmp_path / "contracts.toml"
    config.write_text(
        '[tool.importlinter]\nroot_packages = ["irb_drake"]\ninclude_external_packages = true\n\n'
        '[[tool.importlinter.contracts]]\nname = "systems without pydrake"\ntype = "forbidden"\n'
        'source_modules = ["irb_drake.systems"]\nforbidden_modules = ["pydrake"]\n'
    )
    proc = lint(config)
    assert proc.returncode != 0 and "BROKEN" in proc.stdout


@pytest.mark.slow
def test_the_pure_layers_type_check(tmp_path):
    """mypy over the files of ``[tool.mypy]`` in pyproject.toml: the model, the law and the layers between."""
    proc = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path / "mypy-cache")],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.startswith("Success: no issues found")


def _layer_of(module: str, layers: list[str]) -> int:
    """Index of the layer (of ``[tool.importlinter]``'s layers contract, top first) that holds ``module``."""
    for index, layer in enumerate(layers):
        if any(module == name or module.startswith(name + ".") for name in (p.strip() for p in layer.split("|"))):
            return index
    return -1


def cimport_violations(root: Path, layers: list[str]) -> list[str]:
    """The compiled modules' ``cython.cimports`` of the package that the layers contract forbids: import-linter
    sees them as imports of the external package ``cython``, so this reads them from the sources."""
    import re

    found = []
    for path in sorted(root.rglob("*.py")):
        module = ".".join(path.relative_to(root.parent).with_suffix("").parts)
        for target in re.findall(r"^from cython\.cimports\.(irb_drake[\w.]*) import", path.read_text(), re.M):
            mine, theirs = _layer_of(module, layers), _layer_of(target, layers)
            if mine >= 0 and theirs >= 0 and theirs < mine:
                found.append(f"{module} cimports {target}, a layer above it")
    return found


def _layers() -> list[str]:
    import tomllib

    contracts = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
    return next(c["layers"] for c in contracts if c["type"] == "layers")


def test_the_compiled_modules_cimports_keep_the_layers():
    assert cimport_violations(REPO / "irb_drake", _layers()) == []


def test_a_cimport_across_the_layers_is_reported(tmp_path):
    package = tmp_path / "irb_drake" / "control"
    package.mkdir(parents=True)
    (package / "law.py").write_text("from cython.cimports.irb_drake.loop.closed_loop import compiled_cycle\n")
    assert cimport_violations(tmp_path / "irb_drake", _layers()) == [
        "irb_drake.control.law cimports irb_drake.loop.closed_loop, a layer above it"
    ]


#: The oracle tests of the compiled modules (MultibodyPlant, Pinocchio, LAPACK, the paper's equations): run
#: again, on the uncompiled sources, by the test below.
UNCOMPILED_ORACLES = (
    "tests/control/test_damped_solution.py",
    "tests/control/test_estimator.py",
    "tests/control/test_weighting.py",
    "tests/model/test_kinematics.py",
    "tests/control/test_law_on_any_arm.py",
    "tests/model/test_plant_kinematics.py",
    "tests/systems/test_servo.py",
    "tests/model/test_inverse_kinematics.py",
)


@pytest.mark.slow
def test_the_oracle_tests_pass_on_the_uncompiled_sources(tmp_path):
    """The same ``.py`` files, run as plain Python (``IRB_DRAKE_UNCOMPILED=1``), pass the same oracle tests."""
    from irb_drake.compiled import UNCOMPILED_SWITCH

    env = {**os.environ, UNCOMPILED_SWITCH: "1"}
    command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-x", *UNCOMPILED_ORACLES]
    done = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert re.search(r"\b\d{2,} passed\b", done.stdout.splitlines()[-1]), done.stdout[-500:]


@pytest.mark.slow
def test_mypy_with_the_projects_settings_reports_code_after_a_return(tmp_path):
    (tmp_path / "dead.py").write_text("def f(x: int) -> int:\n    return x\n    print(x)\n")
    checked = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(REPO / "pyproject.toml"), str(tmp_path / "dead.py")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert "dead.py:3: error: Statement is unreachable" in checked.stdout, checked.stdout
