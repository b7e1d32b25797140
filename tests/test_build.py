"""The build (``setup.py``): a change to a C interface regenerates the C of every module that cimports it."""

from __future__ import annotations

import ast
import os
import shutil
from pathlib import Path

from irb_drake.compiled import COMPILED_MODULES

REPO = Path(__file__).resolve().parent.parent


def _load_setup(root: Path):
    """``setup.py``'s functions for a copy of the tree at ``root``, without running its ``setup()``."""
    text = (REPO / "setup.py").read_text().split("\nsetup(", 1)[0]
    namespace = {"__file__": str(root / "setup.py"), "__name__": "irb_drake_setup"}
    exec(compile(text, str(REPO / "setup.py"), "exec"), namespace)
    return namespace


def _cimporters_of(pxd: str) -> set[str]:
    """The compiled modules whose ``.py`` cimports the module ``pxd`` in any form (an AST walk)."""
    found = set()
    for name in COMPILED_MODULES:
        tree = ast.parse((REPO / Path(*name.split("."))).with_suffix(".py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cython.cimports."):
                target = node.module.removeprefix("cython.cimports.")
                if target == pxd or any(f"{target}.{alias.name}" == pxd for alias in node.names):
                    found.add(name)
    return found


def test_a_newer_pxd_drops_the_c_of_every_module_that_cimports_it(tmp_path):
    """``layout`` is cimported through its package (``from cython.cimports.irb_drake.control import layout``),
    which Cython's own dependency check does not see: before the fix, a new field in ``layout.pxd`` left
    ``bounded_solve``'s C, and so its settings size, as they were."""
    shutil.copytree(REPO / "irb_drake", tmp_path / "irb_drake", ignore=shutil.ignore_patterns("*.so", "*.c"))
    setup = _load_setup(tmp_path)
    old = 1_000_000_000
    for name in COMPILED_MODULES:
        c_file = (tmp_path / Path(*name.split("."))).with_suffix(".c")
        c_file.write_text("/* generated */\n")
        os.utime(c_file, (old + 10, old + 10))
    for source in (tmp_path / "irb_drake").rglob("*.p*"):
        if source.suffix in (".py", ".pxd"):
            os.utime(source, (old, old))
    os.utime(tmp_path / "irb_drake/control/layout.pxd", (old + 20, old + 20))  # edited after the last build

    setup["_drop_stale_c"](setup["_sources"]())

    left = {name for name in COMPILED_MODULES if (tmp_path / Path(*name.split("."))).with_suffix(".c").is_file()}
    importers = _cimporters_of("irb_drake.control.layout")
    assert "irb_drake.control.bounded_solve" in importers
    assert not (importers & left)
    assert "irb_drake.model.joint_limits" in left  # cimports nothing: its C stays
