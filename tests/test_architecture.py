"""The layers of the package, checked from its imports by import-linter (contracts in pyproject.toml)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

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
