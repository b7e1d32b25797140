"""The compiled cycle and the batch engine agree with the numpy reference and the Drake diagram."""

from __future__ import annotations

import dataclasses
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb_drake.batch import simulate_batch
from irb_drake.cases import BUILTIN_CASES
from irb_drake.compiled_cycle import compiled_ik_cycle
from irb_drake.diagram import build_case_diagram
from irb_drake.estimator import SingularValueEstimate, estimate_from_svd
from irb_drake.ik_cycle import ik_cycle
from irb_drake.kinematics import kinematics
from irb_drake.parameters import IKParameters
from irb_drake.robot import IRB2000
from irb_drake.simulation import run_case, simulate

unit = st.floats(0.0, 1.0)


def assert_cycles_equal(a, b):
    for name, x, y in zip(a._fields, a, b, strict=True):
        if isinstance(x, SingularValueEstimate):
            # sigma = sqrt(1/|x| - lambda^2) turns rounding of order 1e-17 into 1e-9 near sigma = 0: compare sigma^2
            for field in ("sigma5", "sigma6"):
                np.testing.assert_allclose(getattr(y, field) ** 2, getattr(x, field) ** 2, rtol=1e-9, atol=1e-12)
            for field in ("v5", "v6"):
                np.testing.assert_allclose(getattr(y, field), getattr(x, field), rtol=1e-9, atol=1e-9)
        else:
            np.testing.assert_allclose(np.asarray(y, float), np.asarray(x, float), rtol=1e-9, atol=1e-11, err_msg=name)


@settings(max_examples=300, deadline=None)
@given(
    q_unit=st.lists(unit, min_size=6, max_size=6),
    v=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6),
    offset=st.lists(st.floats(-0.02, 0.02), min_size=3, max_size=3),
    scheme=st.sampled_from(["dls", "wdls"]),
    estimator=st.sampled_from(["one", "two"]),
    damping=st.sampled_from(["variable", "constant"]),
    gain=st.floats(0.0, 20.0),
    shaping=st.booleans(),
    epsilon=st.floats(0.01, 0.3),
    stale=st.floats(0.0, 0.2),
)
def test_compiled_cycle_equals_numpy_cycle(
    q_unit, v, offset, scheme, estimator, damping, gain, shaping, epsilon, stale
):
    q = IRB2000.lower_limits + np.array(q_unit) * (IRB2000.upper_limits - IRB2000.lower_limits)
    params = IKParameters(
        scheme=scheme, estimator=estimator, damping=damping, feedback_gain=gain, gain_shaping=shaping, epsilon=epsilon
    )
    k = kinematics(q)
    estimate = estimate_from_svd(kinematics(q + stale).J)
    args = (q, k.p_m + np.array(offset), k.R, np.array(v), estimate, params.cycle_settings())
    assert_cycles_equal(ik_cycle(*args), compiled_ik_cycle(*args))


def test_compiled_cycle_takes_the_same_fallback_at_an_exact_singularity():
    q = np.array([0.0, 0.3, -1.5, 0.4, 0.0, 0.2])  # q5 = 0: J is singular
    params = IKParameters(lambda_max=0.0)  # plain inverse: lambda = 0
    k = kinematics(q)
    estimate = estimate_from_svd(kinematics(q + 0.3).J)  # a stale estimate far from singular
    args = (q, k.p_m, k.R, np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0]), estimate, params.cycle_settings())
    a, b = ik_cycle(*args), compiled_ik_cycle(*args)
    assert bool(a.damping_fallback) and bool(b.damping_fallback)
    assert_cycles_equal(a, b)


def test_compiled_cycle_refuses_the_svd_baseline():
    q = np.array(BUILTIN_CASES["traj1-dls"].q0)
    k = kinematics(q)
    with pytest.raises(ValueError, match="on-line estimators"):
        compiled_ik_cycle(
            q, k.p_m, k.R, np.zeros(6), estimate_from_svd(k.J), IKParameters(estimator="svd").cycle_settings()
        )


@pytest.mark.parametrize("name", ["traj1-wdls-fb", "traj2-a"])
def test_diagram_with_the_compiled_cycle_matches_the_numpy_diagram(name):
    case = BUILTIN_CASES[name]
    numpy_logs = run_case(case).logs
    compiled_logs = simulate(build_case_diagram(case, cycle_function=compiled_ik_cycle), len(numpy_logs["t"]) - 1)
    for key in numpy_logs:
        np.testing.assert_allclose(compiled_logs[key], numpy_logs[key], rtol=1e-9, atol=1e-9, err_msg=key)


@pytest.mark.parametrize(
    "group", [["traj1-dls", "traj1-wdls", "traj1-dls-fb", "traj1-wdls-fb"], ["traj2-a", "traj2-b"]]
)
def test_batch_engine_agrees_with_the_drake_diagram(group):
    cases = [BUILTIN_CASES[n] for n in group]
    batch = simulate_batch(cases)
    for i, case in enumerate(cases):
        drake = run_case(case)
        logs = batch.run_logs(i)
        assert set(logs) == set(drake.logs)
        for key in drake.logs:
            np.testing.assert_allclose(logs[key], drake.logs[key], rtol=0, atol=1e-9, err_msg=f"{case.name} {key}")
        summary = batch.summaries()[i]
        for key, value in drake.summary.items():
            if isinstance(value, float):
                assert summary[key] == pytest.approx(value, abs=1e-9), key
            else:
                assert summary[key] == pytest.approx(value, abs=1e-9) if value else summary[key] == value, key


def test_batch_rejects_mixed_durations_and_unknown_signals():
    with pytest.raises(ValueError, match="same number of periods"):
        simulate_batch([BUILTIN_CASES["traj1-dls"], BUILTIN_CASES["traj2-a"]])
    with pytest.raises(ValueError, match="unknown signals"):
        simulate_batch([BUILTIN_CASES["traj1-dls"]], record=["q", "torque"])


def test_batch_of_parameter_variants_runs_each_with_its_own_settings():
    base = BUILTIN_CASES["traj1-wdls"]
    variants = [base.replace(name=f"v{i}", ik=dataclasses.replace(base.ik, w_min=w)) for i, w in enumerate((0.1, 1.0))]
    batch = simulate_batch(variants, record=["translation_error"])
    e_t = np.linalg.norm(batch.logs["translation_error"][:, -1], axis=-1)
    dls = run_case(BUILTIN_CASES["traj1-dls"]).summary["final_translation_error_m"]
    assert e_t[1] == pytest.approx(dls, abs=1e-9)  # w_min = 1 is the plain DLS
    assert e_t[0] == pytest.approx(run_case(base).summary["final_translation_error_m"], abs=1e-9)


FIRST_CALL = """
import numpy as np
from irb_drake.compiled_cycle import compiled_ik_cycle
from irb_drake.ik_cycle import initial_estimate
from irb_drake.parameters import IKParameters
s = IKParameters().cycle_settings()
q = np.array([0.0, 0.2, -1.5, 0.0, 0.1, 0.0])
compiled_ik_cycle(q, np.zeros(3), np.eye(3), np.zeros(6), initial_estimate(q, s), s)
compiled_ik_cycle(q, np.zeros(3), np.eye(3), np.zeros(6), initial_estimate(q, s), s)
"""


def test_the_first_compilation_is_announced_on_one_line_and_later_processes_use_the_cache(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")}
    first = subprocess.run([sys.executable, "-c", FIRST_CALL], capture_output=True, text=True, env=env, check=True)
    lines = first.stderr.splitlines()
    assert len(lines) == 1, first.stderr
    assert re.fullmatch(
        r"numba: compiling the control cycle \(once; cached on disk for later runs\) \.\.\. done in "
        r"\d+\.\d s",
        lines[0],
    )
    again = subprocess.run([sys.executable, "-c", FIRST_CALL], capture_output=True, text=True, env=env, check=True)
    assert again.stderr == ""
