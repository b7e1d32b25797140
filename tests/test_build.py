"""The build (``setup.py``): the compiled modules joined into one engine, rebuilt when a C interface changes."""

from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from irb_drake.compiled import COMPILED_MODULES, ENGINE_MODULES, UNCOMPILED_SWITCH, engine_of

REPO = Path(__file__).resolve().parent.parent


def _load_setup(root: Path):
    """``setup.py``'s functions for a copy of the tree at ``root``, without running its ``setup()``."""
    text = (REPO / "setup.py").read_text().split("\nsetup(", 1)[0]
    namespace = {"__file__": str(root / "setup.py"), "__name__": "irb_drake_setup"}
    exec(compile(text, str(REPO / "setup.py"), "exec"), namespace)
    return namespace


def _copy_of_sources(root: Path) -> Path:
    shutil.copytree(REPO / "irb_drake", root / "irb_drake", ignore=shutil.ignore_patterns("*.so", "*.c"))
    return root


def test_a_newer_pxd_drops_the_engine_c_even_through_its_package(tmp_path):
    """``layout`` is cimported through its package (``from cython.cimports.irb_drake.control import layout``),
    which Cython's own dependency check does not see: before the fix, a new field in ``layout.pxd`` left the C,
    and so the settings' size in it, as they were."""
    setup = _load_setup(_copy_of_sources(tmp_path))
    setup["_write_engine_sources"]()
    sources = [setup["_engine_source"](name) for name in ENGINE_MODULES]
    assert all("from cython.cimports.irb_drake.control import layout as L" in s.read_text() for s in sources)
    c_files = [source.with_suffix(".c") for source in sources]
    old = 1_000_000_000
    for c_file in c_files:
        c_file.write_text("/* generated */\n")
        os.utime(c_file, (old + 10, old + 10))
    for path in [*(tmp_path / "irb_drake").rglob("*.p*"), *sources[0].parent.glob("*.p*")]:
        if path.suffix in (".py", ".pxd"):
            os.utime(path, (old, old))

    setup["_drop_stale_c"](setup["_sources"]())
    assert all(c_file.is_file() for c_file in c_files)  # nothing is newer than the C: it stays

    os.utime(tmp_path / "irb_drake/control/layout.pxd", (old + 20, old + 20))  # edited after the last build
    setup["_drop_stale_c"](setup["_sources"]())
    assert not any(c_file.is_file() for c_file in c_files)


def test_an_extension_s_c_is_dropped_when_the_extension_it_cimports_changes(tmp_path):
    """The study's engine cimports the law's (``from cython.cimports.irb_drake._engine import ...``), whose joined
    ``.pxd`` is in the build's folder, not the package's."""
    setup = _load_setup(_copy_of_sources(tmp_path))
    setup["_write_engine_sources"]()
    law, study = (setup["_engine_source"](name) for name in ENGINE_MODULES)
    assert "from cython.cimports.irb_drake._engine import" in study.read_text()
    old = 1_000_000_000
    for path in [*(tmp_path / "irb_drake").rglob("*.p*"), *law.parent.glob("*.p*")]:
        if path.suffix in (".py", ".pxd"):
            os.utime(path, (old, old))
    for source in (law, study):
        source.with_suffix(".c").write_text("/* generated */\n")
        os.utime(source.with_suffix(".c"), (old + 10, old + 10))
    os.utime(law.with_suffix(".pxd"), (old + 20, old + 20))  # a C interface of the law changed
    setup["_drop_stale_c"](setup["_sources"]())
    assert not study.with_suffix(".c").is_file()


def _defined_at_top(path: Path) -> set[str]:
    """The names a source's top level defines with ``def``, ``class`` or an assignment (an AST walk)."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names |= {leaf.id for target in node.targets for leaf in ast.walk(target) if isinstance(leaf, ast.Name)}
    return names


def test_each_joined_source_defines_its_modules_names_once(tmp_path):
    setup = _load_setup(_copy_of_sources(tmp_path))
    names, _ = setup["_write_engine_sources"]()
    assert sorted(m for members in ENGINE_MODULES.values() for m in members) == sorted(COMPILED_MODULES)
    for extension, members in ENGINE_MODULES.items():
        source = setup["_engine_source"](extension)
        joined = _defined_at_top(source)
        for module in members:
            own = _defined_at_top(REPO.joinpath(*module.split(".")).with_suffix(".py"))
            assert own <= joined and own <= set(names[module])
        tree = ast.parse(source.read_text())
        definitions = [node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))]
        assert len(definitions) == len(set(definitions))
        # no member is imported or cimported by another of its extension, and a compiled module of the other
        # extension is cimported from that extension
        cimported = [
            (node.module or "").removeprefix("cython.cimports.")
            for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cython.cimports.")
        ]
        assert not set(cimported) & set(COMPILED_MODULES)
        python_imported = [node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)]
        assert not [m for m in python_imported if m in members]


def test_two_modules_that_define_one_name_stop_the_build_naming_both(tmp_path):
    setup = _load_setup(_copy_of_sources(tmp_path))
    with (tmp_path / "irb_drake/control/svd.py").open("a") as svd:
        svd.write("\n\ndef closed_form_kinematics(q):\n    return q\n")
    with pytest.raises(SystemExit) as stopped:
        setup["_write_engine_sources"]()
    assert str(stopped.value) == (
        "error: irb_drake.control.svd and irb_drake.model.kinematics both define 'closed_form_kinematics': "
        "the joined engine needs one"
    )


LIST_NAMES = """
import importlib, json, sys
from irb_drake.compiled import COMPILED_MODULES
print(json.dumps({m: sorted(n for n in vars(importlib.import_module(m)) if not n.startswith("__"))
                  for m in COMPILED_MODULES}))
"""


def _c_only(module: str) -> set[str]:
    """The names of a module that exist in C alone when compiled: ``cdef`` functions of its ``.pxd``, the
    constants its ``.py`` declares with ``cython.declare``, and what it cimports."""
    base = REPO.joinpath(*module.split("."))
    source = base.with_suffix(".py").read_text()
    names = set(re.findall(r"^cdef (?!class)[^(=]*?\b(\w+)\(", base.with_suffix(".pxd").read_text(), re.M))
    names |= set(re.findall(r"^(\w+) = cython\.declare\(", source, re.M))
    for node in ast.parse(source).body:
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cython.cimports."):
            names |= {alias.asname or alias.name for alias in node.names}
    return names


def test_each_compiled_module_holds_the_names_its_source_defines():
    """A compiled module (a view of the engine) has the attributes its source has when it runs uncompiled, but
    for the names that only C sees."""

    def names(env: dict[str, str]) -> dict[str, list[str]]:
        done = subprocess.run([sys.executable, "-c", LIST_NAMES], env=env, capture_output=True, text=True, check=True)
        return json.loads(done.stdout)

    compiled = names({k: v for k, v in os.environ.items() if k != UNCOMPILED_SWITCH})
    uncompiled = names({**os.environ, UNCOMPILED_SWITCH: "1"})
    for module in COMPILED_MODULES:
        missing = set(uncompiled[module]) - set(compiled[module])
        assert set(compiled[module]) <= set(uncompiled[module]), module
        # what only the compiler reads: C names, and the imports of Cython and of the future
        assert missing <= _c_only(module) | {"cython", "annotations"}, (module, missing - _c_only(module))
    assert "dls_cycle" in compiled["irb_drake.control.cycle"]
    import irb_drake.control.damping as damping  # and its source's docstring

    assert damping.__doc__.startswith("The variable damping factor (paper eq. 10")
    assert engine_of("irb_drake.control.cycle") == "irb_drake._engine"


@pytest.mark.parametrize("first", ["irb_drake.control.feedback", "irb_drake.loop.closed_loop", "irb_drake"])
def test_any_compiled_module_may_be_imported_first(first):
    """The engine's own imports (``loop.tracking_status``) import compiled modules while the engine starts: a
    view imported before the engine finds the names defined so far.  Before views resolved names lazily,
    ``feedback`` first failed with ``cannot import name 'spatial_within'``."""
    code = f"import {first}, irb_drake.loop.tracking_status, irb_drake.control.feedback as f; print(f.spatial_within)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "cyfunction spatial_within" in done.stdout


def test_a_checkout_whose_engine_is_not_built_says_so(tmp_path):
    _copy_of_sources(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    env.pop(UNCOMPILED_SWITCH, None)
    # -S: without site-packages, where this environment's own install of the package would be found
    command = [sys.executable, "-S", "-c", "import irb_drake.control.cycle"]
    done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 1
    assert done.stderr.strip().splitlines()[-1] == (
        "ImportError: irb_drake.control.cycle is compiled at install and this checkout's engine is not built: run "
        f"`pip install -e .`, or run the sources with {UNCOMPILED_SWITCH}=1"
    )


def test_a_build_drops_the_per_module_c_and_modules_of_older_builds_and_nothing_else(tmp_path):
    import sysconfig

    setup = _load_setup(_copy_of_sources(tmp_path))
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    control = tmp_path / "irb_drake" / "control"
    old = [control / "cycle.c", control / f"cycle{suffix}", tmp_path / "irb_drake/model" / f"kinematics{suffix}"]
    kept = [control / "notes.c", control / f"layout{suffix}", control / "cycle.py", control / "cycle.pxd"]
    for path in old + kept[:2]:
        path.write_text("left by an older build\n")
    setup["_drop_per_module_builds"]()
    assert not any(path.exists() for path in old)
    assert all(path.exists() for path in kept)  # not a compiled module's build, or a source
