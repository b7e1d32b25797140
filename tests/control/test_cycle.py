"""The one control law against the paper's equations written here in plain numpy; the closed loop written once.

The oracle below restates ``docs/method.md`` sections 3-6 with dense numpy
(np.linalg.solve, np.cross, a formed W), independently of the compiled law's
in-place loops. The batch engine and the Drake Diagram run the same compiled
functions: they agree bitwise, whatever else is in the batch and however many
threads run it.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from irb_drake.compiled import UNCOMPILED_SWITCH, engine_threads
from irb_drake.control.cycle import start_estimate
from irb_drake.control.faults import FAULT_NAMES, RANGE_MARGIN_RAD
from irb_drake.control.saturation import SATURATION_TOLERANCE
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.parameters import IKParameters
from irb_drake.loop.batch import simulate_batch
from irb_drake.model.kinematics import IRB2000_KINEMATICS, kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S as T
from irb_drake.model.robot import IRB2000
from irb_drake.sim.simulation import run_case
from tests.law import estimate_view, one_cycle, run_cycle

LO, HI, SPEED = IRB2000.lower_limits, IRB2000.upper_limits, IRB2000.speed_limits


def oracle_cycle(q, p_d, R_d, v_d, est, params: IKParameters):
    """One cycle from the paper's equations, dense: returns (dq, qdot, lambda, w, rho, e, sigma5, sigma6, crossed)."""
    k = kinematics(q)
    eps, lam_max = params.epsilon, params.lambda_max
    w_min = params.w_min if params.scheme == "wdls" else 1.0
    s6 = est.sigma6
    w = 1.0 if s6 >= eps else w_min + (1 - w_min) * (s6 / eps) ** 2  # eq. 24
    n = np.cross(k.z4, k.z5)
    W = np.eye(6)
    W[3:, 3:] -= (1 - w) * np.outer(n, n)  # eq. 23
    Jt = W @ k.J
    if params.damping == "constant":
        lam2 = lam_max**2
    else:
        lam2 = 0.0 if s6 >= eps else (1 - (s6 / eps) ** 2) * lam_max**2  # eq. 10
    if not params.gain_shaping:
        rho = 1.0
    else:
        rho = 0.0 if s6 <= eps else 1.0 if s6 >= 4 * eps else ((s6 - eps) / (3 * eps)) ** 2  # eq. 27
    nn, ss, aa = k.R.T
    nd, sd, ad = R_d.T
    e = np.concatenate([p_d - k.p_m, 0.5 * (np.cross(nn, nd) + np.cross(ss, sd) + np.cross(aa, ad))])  # eq. 26
    vt = W @ (v_d + rho * params.feedback_gain * e)  # eq. 25
    M = Jt.T @ Jt + lam2 * np.eye(6)
    qdot = np.linalg.solve(M, Jt.T @ vt)  # eq. 4
    x = np.linalg.solve(M, est.v6)  # eqs. 11-13
    sigma6, v6 = np.sqrt(max(1 / np.linalg.norm(x) - lam2, 0.0)), x / np.linalg.norm(x)
    sigma5, crossed = est.sigma5, False
    if params.estimator == "two":  # eqs. 14-17
        z = np.linalg.solve(M, est.v5)
        x5 = z - (v6 @ z) * v6
        sigma5 = np.sqrt(max(1 / np.linalg.norm(x5) - lam2, 0.0))
        if sigma5 < sigma6:
            sigma5, sigma6, crossed = sigma6, sigma5, True
    step = np.clip(qdot * T, -SPEED * T, SPEED * T)
    dq = np.clip(q + step, np.minimum(LO, q), np.maximum(HI, q)) - q
    return dq, qdot, np.sqrt(lam2), w, rho, e, sigma5, sigma6, crossed


unit = st.floats(0.0, 1.0)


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
def test_the_cycle_is_the_papers_equations(
    q_unit, v, offset, scheme, estimator, damping, gain, shaping, epsilon, stale
):
    q = LO + np.array(q_unit) * (HI - LO)
    params = IKParameters(
        scheme=scheme, estimator=estimator, damping=damping, feedback_gain=gain, gain_shaping=shaping, epsilon=epsilon
    )
    k = kinematics(q)
    est = estimate_view(kinematics(q + stale).J)
    p_d, v_d = k.p_m + np.array(offset), np.array(v)
    c = run_cycle(q, p_d, k.R, v_d, est, params.cycle_settings())
    assume(not c.damping_fallback)  # the fallback is this implementation's guard, tested on its own below
    dq, qdot, lam, w, rho, e, sigma5, sigma6, crossed = oracle_cycle(q, p_d, k.R, v_d, est, params)
    scale = max(1.0, np.abs(qdot).max())
    np.testing.assert_allclose(c.solved_joint_velocity, qdot, rtol=1e-7, atol=1e-9 * scale)
    np.testing.assert_allclose(c.joint_increments, dq, rtol=1e-7, atol=1e-9 * scale * T)
    np.testing.assert_allclose([c.damping, c.wrist_weight, c.feedback_shaping], [lam, w, rho], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(c.pose_error, e, atol=1e-14)
    # sigma = sqrt(1/|x| - lambda^2) turns rounding of order 1e-17 into 1e-9 near sigma = 0: compare sigma^2
    np.testing.assert_allclose(
        [c.estimate.sigma5**2, c.estimate.sigma6**2], [sigma5**2, sigma6**2], rtol=1e-7, atol=1e-12
    )
    assert c.estimate_crossing == crossed
    assert np.all(np.abs(c.joint_increments) <= SPEED * T * (1 + 1e-12))


def test_the_fallback_damps_a_plain_inverse_at_an_exact_singularity():
    q = np.array([0.0, 0.3, -1.5, 0.4, 0.0, 0.2])  # q5 = 0: J is singular
    params = IKParameters(lambda_max=0.0)  # the plain inverse: lambda = 0
    k = kinematics(q)
    stale = estimate_view(kinematics(q + 0.3).J)  # a stale estimate far from singular
    v = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    c = run_cycle(q, k.p_m, k.R, v, stale, params.cycle_settings())
    assert c.damping_fallback and c.damping > 0
    M = k.J.T @ k.J + c.damping**2 * np.eye(6)  # the damped normal equations hold with the raised damping
    np.testing.assert_allclose(M @ c.solved_joint_velocity, k.J.T @ v, atol=1e-9)
    assert np.isfinite(c.joint_increments).all()


GOOD_Q = np.array([0.0, 0.3, -1.5, 0.0, 0.1, 0.0])


@pytest.mark.parametrize(
    ("field", "bad", "flag"),
    [
        ("q", np.array([np.nan, 0.3, -1.5, 0.0, 0.1, 0.0]), "joint_positions_not_finite"),
        ("q", np.array([0.0, 0.3, -1.5, 0.0, 2.0 + 2 * RANGE_MARGIN_RAD, 0.0]), "joint_positions_out_of_range"),
        ("q", np.full(6, 1e308), "joint_positions_out_of_range"),
        ("p_d", np.array([1e308, 0.0, 0.0]), "desired_position_invalid"),
        ("R_d", np.diag([1.0, 1.0, -1.0]), "desired_orientation_invalid"),
        ("v_d", np.array([0.0, np.inf, 0.0, 0.0, 0.0, 0.0]), "desired_velocity_not_finite"),
        ("v_d", np.array([0.0, 0.0, 0.0, 0.0, 1e3, 0.0]), "desired_velocity_absurd"),
    ],
)
def test_faulted_inputs_hold_still_hold_the_estimate_and_limit_nothing(field, bad, flag):
    k = kinematics(GOOD_Q)
    inputs = {"q": GOOD_Q, "p_d": k.p_m, "R_d": k.R, "v_d": np.array([0.1, 0, 0, 0, 0, 0])}
    inputs[field] = bad
    est = estimate_view(k.J)
    c = run_cycle(inputs["q"], inputs["p_d"], inputs["R_d"], inputs["v_d"], est, IKParameters().cycle_settings())
    assert c.fault == FAULT_NAMES[flag]
    np.testing.assert_array_equal(c.joint_increments, 0.0)
    np.testing.assert_array_equal(c.pose_error, 0.0)
    assert not c.command_limited.any() and not c.estimate_crossing and not c.damping_fallback
    np.testing.assert_array_equal(c.estimate.as_vector(), est.as_vector())


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_a_joint_just_outside_its_range_is_not_a_fault_and_never_pushed_further_out(direction):
    q = GOOD_Q.copy()
    q[4] = HI[4] + 0.5 * RANGE_MARGIN_RAD  # joint 5 beyond its range, within the fault margin
    k = kinematics(q)
    v = np.zeros(6)
    v[3:] = direction * 0.5 * k.J[3:, 4]  # turn about joint 5's axis, outwards (+) or back (-)
    c = run_cycle(q, k.p_m, k.R, v, estimate_view(k.J), IKParameters().cycle_settings())
    assert c.fault == 0
    new = q[4] + c.joint_increments[4]
    if direction > 0:
        assert new <= q[4] and c.command_limited[4]
    else:
        assert new < q[4]


def test_speed_saturation_flags_the_limited_joints():
    k = kinematics(GOOD_Q)
    v = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 40.0])  # a fast turn about z: the wrist joints saturate
    c = run_cycle(GOOD_Q, k.p_m, k.R, v, estimate_view(k.J), IKParameters().cycle_settings())
    saturated = np.abs(c.solved_joint_velocity) >= SPEED * (1 - SATURATION_TOLERANCE)
    assert saturated.any()
    np.testing.assert_array_equal(c.command_limited, saturated)
    np.testing.assert_allclose(np.abs(c.joint_velocity_command[saturated]), SPEED[saturated])


# --- the closed loop: the Diagram and the batch engine run the same compiled functions ---------------------


def assert_logs_identical(a: dict, b: dict, label: str):
    assert set(a) == set(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=f"{label} {key}")


@pytest.mark.parametrize(
    "group", [["traj1-dls", "traj1-wdls", "traj1-dls-fb", "traj1-wdls-fb"], ["traj2-a", "traj2-b"]]
)
def test_the_batch_engine_is_the_drake_diagram_bitwise(group):
    cases = [BUILTIN_CASES[n] for n in group]
    batch = simulate_batch(cases)
    summaries = batch.summaries()
    for i, case in enumerate(cases):
        drake = run_case(case)
        assert_logs_identical(batch.run_logs(i), drake.logs, case.name)
        assert summaries[i] == drake.summary


def variants(n: int, seed: int) -> list:
    base = BUILTIN_CASES["traj1-wdls"]
    rng = np.random.default_rng(seed)
    return [
        base.replace(
            name=f"v{i}",
            ik=dataclasses.replace(
                base.ik,
                epsilon=float(rng.uniform(0.01, 0.1)),
                lambda_max=float(rng.uniform(0.0, 0.1)),
                w_min=float(rng.uniform(0.0, 1.0)),
                feedback_gain=float(rng.uniform(0.0, 12.0)),
            ),
        )
        for i in range(n)
    ]


def test_a_run_is_bitwise_independent_of_its_batch_and_of_the_thread_count(monkeypatch):
    cases = variants(24, seed=3)
    signals = ("q", "qdot", "sigma_estimates", "damping", "translation_error")
    alone = simulate_batch([cases[5]], record=signals).run_logs(0)
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    assert engine_threads() == 1
    one_thread = simulate_batch(cases, record=signals)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")  # more threads than this machine's cores, as a cluster node may have
    shuffled = [cases[i] for i in np.random.default_rng(0).permutation(len(cases))]
    many_threads = simulate_batch(shuffled, record=signals)
    assert_logs_identical(one_thread.run_logs(5), alone, "one thread")
    position = next(i for i, c in enumerate(shuffled) if c.name == "v5")
    assert_logs_identical(many_threads.run_logs(position), alone, "shuffled, three threads")


def test_batch_rejects_mixed_durations_and_unknown_signals():
    with pytest.raises(ValueError, match="same number of periods"):
        simulate_batch([BUILTIN_CASES["traj1-dls"], BUILTIN_CASES["traj2-a"]])
    with pytest.raises(ValueError, match="unknown signals"):
        simulate_batch([BUILTIN_CASES["traj1-dls"]], record=["q", "torque"])


NO_COMPILER = """
import json
import sys
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.sim.simulation import run_case
run_case(BUILTIN_CASES["traj2-a"])
compilers = ("numba", "llvmlite", "Cython", "cython")
print(json.dumps(sorted(name for name in sys.modules if name.split(".")[0] in compilers)))
"""


def test_a_run_imports_no_compiler_and_prints_nothing_on_standard_error():
    """The engine was compiled at install: a run loads it, and nothing of Numba, LLVM or Cython."""
    env = {key: value for key, value in os.environ.items() if key != UNCOMPILED_SWITCH}
    done = subprocess.run([sys.executable, "-c", NO_COMPILER], capture_output=True, text=True, check=True, env=env)
    assert done.stderr == ""
    assert json.loads(done.stdout) == []


def test_the_law_takes_read_only_and_strided_arrays_as_they_are():
    """Drake's state values are read-only arrays and a log's columns are strided views: the compiled law reads
    them in place, and computes what it computes from fresh contiguous copies."""
    model = IRB2000_KINEMATICS
    q = np.array([0.1, 0.3, -1.2, 0.4, 0.05, -0.2])
    k = kinematics(q + 0.01)
    settings = IKParameters(scheme="wdls").cycle_settings()
    est = start_estimate(q, settings, model)
    inputs = (q, k.p_m, k.R, np.full(6, 0.01), est)
    fresh = one_cycle(*(np.array(x) for x in inputs), settings, model, 0.012).as_dict()

    def awkward(x):
        strided = np.repeat(np.asarray(x, dtype=float), 2, axis=-1)[..., ::2]
        strided.flags.writeable = False
        return strided

    odd = one_cycle(*(awkward(x) for x in inputs), awkward(settings), model, 0.012).as_dict()
    for name, value in fresh.items():
        np.testing.assert_array_equal(odd[name], value, err_msg=name)


INTERRUPTED = """
import dataclasses
import sys
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.loop.batch import simulate_batch
base = BUILTIN_CASES["traj1-wdls"]
case = base.replace(ik=dataclasses.replace(base.ik, estimator="svd"))  # a full SVD in every cycle
simulate_batch([case], record=("q",))
print("running", flush=True)
try:
    while True:
        simulate_batch([case] * 16, record=("q",))
except KeyboardInterrupt:
    sys.exit(130)
"""


def test_a_ctrl_c_during_the_batch_engine_stops_it_and_prints_nothing():
    """No Python runs inside the compiled engine (its SVD included), so an interrupt cannot land in code that
    must not raise, be printed as ignored and be lost: it stops the caller at once.  One thread: the engine runs
    in the caller's, as a LeafSystem's cycle does, where the interrupt lands."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-c", INTERRUPTED], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    assert proc.stdout.readline() == "running\n"
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and err == ""


def test_the_settings_record_names_every_field_once_and_types_its_flags():
    from irb_drake.control import layout

    params = IKParameters(scheme="wdls", estimator="one", damping="constant", weighting="singular_direction")
    record = layout.settings_record(params.cycle_settings(wrist_joints=(2, 5)))
    assert record.track_sigma5 is False and record.constant_damping is True and record.exact_svd is False
    assert (record.wrist_joint_a, record.wrist_joint_b) == (2, 5)
    assert record.weighting == layout.SINGULAR_DIRECTION_WEIGHTING and record.epsilon == params.epsilon
    with pytest.raises(TypeError, match="exactly the fields"):
        layout.settings_vector(epsilon=0.04)
