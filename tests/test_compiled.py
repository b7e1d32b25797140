"""The compiled engine and its sources: the same code runs uncompiled from its ``.py`` files and computes the same;
an engine older than its sources is named."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from irb_drake.compiled import COMPILED_MODULES, UNCOMPILED_SWITCH, is_compiled
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.batch import simulate_batch
from irb_drake.model.kinematics import IRB2000_KINEMATICS

PLAIN_PYTHON = """
import json
import sys
import numpy as np
from irb_drake.compiled import COMPILED_MODULES, is_compiled
from irb_drake.loop.batch import simulate_batch
from irb_drake.io.cases import BUILTIN_CASES
case = BUILTIN_CASES["traj2-a"].replace(duration=0.12, blend=0.03)
logs = simulate_batch([case], record=("q", "sigma_estimates")).run_logs(0)
from irb_drake.loop.trajectory_measures import trajectory_measures
from irb_drake.model.kinematics import IRB2000_KINEMATICS
np.save("measured.npy", trajectory_measures(IRB2000_KINEMATICS, logs["q"][None])[2])
np.save("q.npy", logs["q"])
np.save("sigma.npy", logs["sigma_estimates"])
from irb_drake.io.parameters import IKParameters
from irb_drake.montecarlo.trajectories import draw_chunk
np.save("starts.npy", np.array([t.case.q0 for t in draw_chunk(1, 0, 12, IKParameters())]))
from irb_drake.model.arm import compiled_arm
from irb_drake.montecarlo.arm_lines import singular_search
q = np.array([0.1, 0.3, -1.2, 0.4, 0.5, 0.2])
lower, upper = IRB2000_KINEMATICS.lower_limits_rad + 0.05, IRB2000_KINEMATICS.upper_limits_rad - 0.05
singular_search(q, np.tile(np.arange(6), (2, 1)), lower, upper, compiled_arm(IRB2000_KINEMATICS), 0.8, 9, 1e-3)
np.save("searched.npy", q)
used = [name for name in COMPILED_MODULES if name in sys.modules]
print(json.dumps({"used": len(used), "compiled": sorted(name for name in used if is_compiled(sys.modules[name]))}))
"""


def test_the_same_code_runs_uncompiled_from_its_sources(tmp_path):
    """``IRB_DRAKE_UNCOMPILED=1`` runs the ``.py`` files themselves, and they compute what the compiled modules
    compute; this process runs the compiled ones."""
    env = {**os.environ, UNCOMPILED_SWITCH: "1"}
    done = subprocess.run([sys.executable, "-c", PLAIN_PYTHON], cwd=tmp_path, env=env, check=True, capture_output=True)
    # every compiled module but the bench's timing loops was imported, and none of them compiled
    assert json.loads(done.stdout) == {"used": len(COMPILED_MODULES) - 1, "compiled": []}
    compiled = simulate_batch(
        [BUILTIN_CASES["traj2-a"].replace(duration=0.12, blend=0.03)], record=("q", "sigma_estimates")
    ).run_logs(0)
    assert all(is_compiled(importlib.import_module(name)) for name in COMPILED_MODULES)
    np.testing.assert_allclose(np.load(tmp_path / "q.npy"), compiled["q"], rtol=0, atol=1e-12)
    from irb_drake.loop.trajectory_measures import trajectory_measures

    measured = trajectory_measures(IRB2000_KINEMATICS, compiled["q"][None])[2]
    np.testing.assert_allclose(np.load(tmp_path / "measured.npy"), measured, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.load(tmp_path / "sigma.npy"), compiled["sigma_estimates"], rtol=0, atol=1e-10)
    from irb_drake.montecarlo.trajectories import draw_chunk

    starts = np.array([t.case.q0 for t in draw_chunk(1, 0, 12, IKParameters())])  # the study's compiled line search
    np.testing.assert_allclose(np.load(tmp_path / "starts.npy"), starts, rtol=0, atol=1e-9)
    from irb_drake.model.arm import compiled_arm
    from irb_drake.montecarlo.arm_lines import singular_search

    q = np.array([0.1, 0.3, -1.2, 0.4, 0.5, 0.2])  # the any-arm search, on the IRb 2000's compiled arm
    lower, upper = IRB2000_KINEMATICS.lower_limits_rad + 0.05, IRB2000_KINEMATICS.upper_limits_rad - 0.05
    singular_search(q, np.tile(np.arange(6), (2, 1)), lower, upper, compiled_arm(IRB2000_KINEMATICS), 0.8, 9, 1e-3)
    np.testing.assert_allclose(np.load(tmp_path / "searched.npy"), q, rtol=0, atol=1e-12)


def test_an_engine_older_than_its_sources_is_named(tmp_path, monkeypatch):
    """An edited checkout runs its old compiled code until it is rebuilt: the package says so on import (a
    RuntimeWarning, which fails this suite), naming the modules."""
    import shutil

    from irb_drake import compiled

    assert compiled.stale_modules() == []  # this build is the sources'
    copy = tmp_path / "irb_drake"
    shutil.copytree(compiled._ROOT / "irb_drake", copy, ignore=shutil.ignore_patterns("*.so", "*.c", "__pycache__"))
    monkeypatch.setattr(compiled, "_ROOT", tmp_path)
    assert compiled.stale_modules() == []
    with (copy / "control" / "damping.py").open("a") as source:
        source.write("# edited\n")
    assert compiled.stale_modules() == ["irb_drake.control.damping"]
    with pytest.warns(RuntimeWarning, match=r"older than its sources \(control\.damping\): rebuild it"):
        compiled.warn_if_stale()
