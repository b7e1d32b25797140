"""The public API: ``import irb_drake`` offers the drop-in, the controller, their parameters, the cases and their
runs, and ``__version__``, each loaded when first used; the README's examples import from the top."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import irb_drake

REPO = Path(__file__).resolve().parent.parent


def test_import_irb_drake_loads_neither_drake_nor_the_engine():
    probe = "import sys, irb_drake; print('pydrake' in sys.modules, 'irb_drake.control.cycle' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["False", "False"]


def test_every_public_name_is_the_object_its_module_defines():
    assert irb_drake.__version__ == version("irb-drake")
    names = [name for name in irb_drake.__all__ if name != "__version__"]
    assert {
        "DampedLeastSquaresIntegrator",
        "DampedLeastSquaresIK",
        "DampedLeastSquaresParameters",
        "IKParameters",
        "build_case_diagram",
        "run_case",
        "load_case",
        "Case",
    } <= set(names)
    for name in names:
        value = getattr(irb_drake, name)
        module = getattr(value, "__module__", None)
        if module is not None and module.startswith("irb_drake."):
            assert getattr(importlib.import_module(module), name) is value, name
    assert sorted(set(dir(irb_drake)) & set(irb_drake.__all__)) == sorted(irb_drake.__all__)


def test_the_package_is_typed_and_the_examples_import_from_the_top():
    assert (Path(irb_drake.__file__).parent / "py.typed").is_file()
    assert 'irb_drake = ["py.typed"]' in (REPO / "pyproject.toml").read_text()
    for page in ("README.md", "docs/drop_in.md"):
        blocks = re.findall(r"^```python\n(.*?)^```", (REPO / page).read_text(), flags=re.S | re.M)
        first = blocks[0]
        assert re.search(r"^from irb_drake import", first, flags=re.M), page
        assert not re.search(r"^from irb_drake\.", first, flags=re.M), page
