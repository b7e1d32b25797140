"""The Monte Carlo study: its reference SVD, its trajectories, its metrics, its statistics, and Dask.

Oracles: LAPACK's SVD (numpy), the closed-form inverse kinematics, the Diagram's
logs and RunSummary for the metrics, SciPy's binomial distribution and Wilson
interval for the statistics, and an in-process run for every distributed one.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from irb_drake.analysis.singular_values import monitor_values_batch, singular_values
from irb_drake.cli import main
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.loop.batch import simulate_batch
from irb_drake.model.inverse_kinematics import inverse_kinematics
from irb_drake.model.kinematics import jacobian, kinematics
from irb_drake.model.robot import CONTROL_PERIOD_S, IRB2000
from irb_drake.montecarlo.chunk import run_chunk
from irb_drake.montecarlo.cli_options import DEFAULT_PARAMETERS
from irb_drake.montecarlo.dataset import completed_chunks, read_results
from irb_drake.montecarlo.dataset_schema import RUNS_SCHEMA, SCHEMA
from irb_drake.montecarlo.execution import run_chunks
from irb_drake.montecarlo.metrics import run_metrics
from irb_drake.montecarlo.statistics import quantile_interval, rate_interval
from irb_drake.montecarlo.study_spec import StudySpec
from irb_drake.montecarlo.trajectories import RANGE_MARGIN_RAD, SINGULARITY_KINDS, draw_chunk
from irb_drake.schemes.catalog import SCHEMES
from irb_drake.sim.simulation import run_case
from tests.conftest import free_port, random_configurations

BATCH = tuple(name for name, s in SCHEMES.items() if s.batchable)
SMALL = StudySpec(seed=7, runs=24, chunk_size=3, parameters=DEFAULT_PARAMETERS, batch_schemes=BATCH, diagram_every=0)


# --- the reference SVD ---------------------------------------------------------------------------------


def test_jacobi_singular_values_match_lapack_on_jacobians_at_and_near_singularities(rng):
    q = random_configurations(rng, 3000)
    q[::3, 4] = rng.choice([0.0, 1e-9, 1e-5], size=len(q[::3]))  # on and near the wrist singularity
    J = jacobian(q)
    reference = np.linalg.svd(J, compute_uv=False)
    ours = singular_values(J)
    np.testing.assert_allclose(ours, reference, rtol=0, atol=1e-13 * reference[:, :1].max())
    assert np.all(np.diff(ours, axis=-1) <= 0)  # descending


def test_jacobi_singular_values_of_tall_random_matrices_and_bad_shapes(rng):
    A = rng.normal(size=(4, 50, 9, 5))
    np.testing.assert_allclose(singular_values(A), np.linalg.svd(A, compute_uv=False), rtol=1e-12, atol=1e-13)
    with pytest.raises(ValueError, match="at least as many rows"):
        singular_values(np.zeros((3, 4)))


@pytest.mark.parametrize("n", [6, 7])
def test_the_monitors_singular_values_are_lapacks_of_w_j_and_of_j(rng, n):
    """``monitor_values`` against LAPACK on W J with W = I - (1 - w) d d^T formed here (eq. 23), for the
    six-joint arm and a redundant one (whose J is wide)."""
    J = rng.normal(size=(200, 6, n))
    J[::4, :, -1] = J[::4, :, 0]  # rank-deficient ones among them
    w = rng.uniform(0.0, 1.0, size=200)
    d = rng.normal(size=(200, 6))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    d[::5] = 0.0  # no weighting direction
    W = np.eye(6) - (1.0 - w)[:, None, None] * d[:, :, None] * d[:, None, :]
    values = monitor_values_batch(J, w, d)
    m = min(6, n)
    np.testing.assert_allclose(values[:, :m], np.linalg.svd(W @ J, compute_uv=False), rtol=0, atol=1e-13)
    np.testing.assert_allclose(values[:, m:], np.linalg.svd(J, compute_uv=False), rtol=0, atol=1e-13)


# --- the trajectories ----------------------------------------------------------------------------------


def test_each_trajectory_passes_its_singular_configuration_halfway_within_the_ranges():
    trajectories = draw_chunk(seed=3, chunk=2, chunk_size=24, params=DEFAULT_PARAMETERS)
    assert [t.run for t in trajectories] == list(range(48, 72))
    assert {t.kind for t in trajectories} == set(SINGULARITY_KINDS)
    for t in trajectories:
        q0, q_s = np.array(t.case.q0), t.q_singular_rad
        for q in (q0, q_s):
            assert np.all(q >= IRB2000.lower_limits + RANGE_MARGIN_RAD - 1e-12)
            assert np.all(q <= IRB2000.upper_limits)
        start, middle = kinematics(q0), kinematics(q_s)
        # The line is held at the start orientation, which is that of q_s, and its midpoint is q_s's position.
        np.testing.assert_allclose(start.R, middle.R, atol=1e-9)
        np.testing.assert_allclose(start.p_m + np.array(t.case.dp) / 2, middle.p_m, atol=1e-9)
        solution = inverse_kinematics(middle.p_m, middle.R, q_s)
        np.testing.assert_allclose(solution.q_rad, q_s, atol=1e-6)
        sigma = np.linalg.svd(jacobian(q_s), compute_uv=False)
        parts = t.kind.split("+")
        if "wrist" in parts or "shoulder" in parts:
            assert sigma[-1] < 1e-9, (t.kind, sigma)
        if "reach" in parts:
            assert q_s[2] == IRB2000.upper_limits[2]
        end = middle.p_m + np.array(t.case.dp) / 2
        if t.target_reachable:  # the end pose has a solution: the closed form puts the arm there
            np.testing.assert_allclose(kinematics(inverse_kinematics(end, middle.R, q_s).q_rad).p_m, end, atol=1e-9)
    others = [t for t in trajectories if "reach" not in t.kind]
    assert any(t.target_reachable for t in others)


def test_the_diagram_subsample_holds_every_kind_equally():
    spec = replace(SMALL, runs=6000, diagram_every=50)
    sampled = [run for run in range(spec.runs) if spec.through_diagram(run)]
    assert len(sampled) == spec.runs // spec.diagram_every
    kinds = [SINGULARITY_KINDS[run % len(SINGULARITY_KINDS)] for run in sampled]
    assert {kinds.count(k) for k in SINGULARITY_KINDS} == {len(sampled) // len(SINGULARITY_KINDS)}
    assert not any(replace(spec, diagram_every=0).through_diagram(run) for run in range(100))


def test_a_study_with_a_short_last_chunk_runs_each_run_once():
    spec = replace(SMALL, runs=7, chunk_size=3, batch_schemes=("dls",))
    runs = [run for c in range(spec.chunks) for run in run_chunk(spec, c).results["run"].to_pylist()]
    assert runs == list(range(7))


def test_a_chunk_is_drawn_from_its_seed_and_index_alone():
    a = draw_chunk(1, 5, 6, DEFAULT_PARAMETERS)
    b = draw_chunk(1, 5, 6, DEFAULT_PARAMETERS)
    c = draw_chunk(1, 6, 6, DEFAULT_PARAMETERS)
    assert [t.case for t in a] == [t.case for t in b]
    assert [t.case.q0 for t in a] != [t.case.q0 for t in c]


# --- the metrics ---------------------------------------------------------------------------------------


def _episodes(flags: np.ndarray) -> int:
    return int(flags[0]) + int(np.sum(flags[1:] & ~flags[:-1]))


@pytest.mark.parametrize("name", ["traj2-a", "traj2-b", "traj1-wdls-fb"])
def test_metrics_agree_with_the_diagram_run_and_its_summary(name):
    case = BUILTIN_CASES[name]
    result = run_case(case)  # the Diagram, with the monitor's LAPACK SVD and the controller's own errors
    logs, s = result.logs, result.summary
    batch = simulate_batch([case])
    m = {
        k: float(v[0])
        for k, v in run_metrics(batch.logs, case.ik.epsilon, CONTROL_PERIOD_S, case.ik.scheme == "wdls").items()
    }
    assert m["final_translation_error_m"] == pytest.approx(s.final_translation_error_m, rel=1e-9, abs=1e-12)
    assert m["final_orientation_error_rad"] == pytest.approx(s.final_orientation_error_rad, rel=1e-9, abs=1e-12)
    assert m["peak_speed_fraction"] == pytest.approx(max(s.peak_speed_fraction_of_limit), rel=1e-12)
    plain = logs["jacobian_singular_values"][:, 5]
    assert m["min_sigma6"] == pytest.approx(plain.min(), rel=1e-9)
    assert m["time_singular_s"] == pytest.approx(np.sum(plain[:-1] < case.ik.epsilon) * CONTROL_PERIOD_S)
    assert m["crossings_detected"] == len(s.sigma_crossings_s)
    # The miss, written here from its definition: the estimate nearer sigma5 than sigma6 inside the region.
    true5, true6 = logs["singular_values"][:, 4], logs["singular_values"][:, 5]
    estimate = logs["sigma_estimates"][:, 1]
    missed = (np.abs(estimate - true5) < np.abs(estimate - true6)) & (true6 < case.ik.epsilon)
    assert m["estimate_misses"] == _episodes(missed)


def test_the_single_estimate_misses_trajectory_2s_wrist_singularity_and_two_estimates_do_not():
    cases = [BUILTIN_CASES["traj2-a"], BUILTIN_CASES["traj2-b"]]
    assert [c.ik.estimator for c in cases] == ["two", "one"]
    batch = simulate_batch(cases)
    m = run_metrics(batch.logs, 0.04, CONTROL_PERIOD_S)
    assert m["estimate_misses"][0] == 0 and m["crossings_detected"][0] == 2
    assert m["estimate_misses"][1] >= 1 and m["crossings_detected"][1] == 0


def test_a_chunks_table_has_the_schema_and_one_row_per_run_and_scheme():
    spec = replace(SMALL, chunk_size=8, diagram_schemes=("sdls",), diagram_every=2)
    tables = run_chunk(spec, 1)
    table = tables.results  # runs 8-15: of the blocks of six runs 1 (6-11) and 2 (12-17), block 2 is sampled
    assert table.schema.equals(SCHEMA, check_metadata=True)
    assert tables.runs.schema.equals(RUNS_SCHEMA, check_metadata=True)
    drawn = draw_chunk(spec.seed, 1, spec.chunk_size, spec.parameters)  # the runs' own table: one row each, as drawn
    assert tables.runs["run"].to_pylist() == [t.run for t in drawn] == list(range(8, 16))
    assert tables.runs["q0_rad"].to_pylist() == [list(t.case.q0) for t in drawn]
    assert tables.runs["dp_m"].to_pylist() == [list(t.case.dp) for t in drawn]
    assert tables.runs["q_singular_rad"].to_pylist() == [t.q_singular_rad.tolist() for t in drawn]
    assert table.num_rows == 8 * len(BATCH) + 4
    diagram = table.filter(table["engine"].to_numpy(zero_copy_only=False) == "diagram")
    assert diagram["run"].to_pylist() == [12, 13, 14, 15] and diagram["crossings_detected"].null_count == 4
    pinv = table.filter(table["scheme"].to_numpy(zero_copy_only=False) == "pinv")
    assert set(pinv["lambda_max"].to_pylist()) == {0.0}  # the scheme's parameters, not the study's
    assert table.equals(run_chunk(spec, 1).results)


# --- statistics ----------------------------------------------------------------------------------------


def test_quantile_intervals_are_the_binomial_order_statistics(rng):
    x = rng.uniform(size=20_000)
    for p in (0.5, 0.99):
        estimate, lo, hi = quantile_interval(x, p)
        ranks = stats.binom.ppf([0.025, 0.975], len(x), p)  # the exact binomial ranks
        s = np.sort(x)
        assert s[int(ranks[0]) - 2] <= lo <= s[int(ranks[0]) + 1]
        assert s[int(ranks[1]) - 2] <= hi <= s[int(ranks[1]) + 1]
        assert lo <= estimate <= hi and lo <= p <= hi


def test_rate_intervals_are_wilsons():
    for k, n in [(0, 60), (3, 60), (500, 1000)]:
        p, lo, hi = rate_interval(k, n)
        ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert p == k / n and lo == pytest.approx(ci.low, abs=1e-9) and hi == pytest.approx(ci.high, abs=1e-9)


# --- the command and Dask ------------------------------------------------------------------------------


def test_a_study_on_a_local_cluster_that_loses_a_worker_gives_the_in_process_results(tmp_path):
    run_chunks(SMALL, tmp_path / "in_process", progress=False)
    killed = []

    def kill_one_worker(chunk, client):
        if not killed:
            victim = sorted(client.run(os.getpid).values())[0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    report = run_chunks(SMALL, tmp_path / "cluster", workers=2, progress=False, on_chunk=kill_one_worker)
    assert killed and report.chunks_run == SMALL.chunks
    assert completed_chunks(tmp_path / "cluster", SMALL) == set(range(SMALL.chunks))
    assert read_results(tmp_path / "cluster").equals(read_results(tmp_path / "in_process"))


def chunk_files(out: Path, chunk: int) -> list[Path]:
    """The files of one chunk, one per scheme."""
    return sorted((out / "results.parquet").glob(f"scheme=*/*/chunk-{chunk:06d}.parquet"))


def _cli(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "irb_drake.cli", "study", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_chunks_run_side_by_side_in_process_write_what_one_at_a_time_does_and_each_is_recorded(tmp_path, monkeypatch):
    tables = []
    for threads in ("1", "2"):  # one chunk at a time; two side by side, each on one engine thread
        monkeypatch.setenv("OMP_NUM_THREADS", threads)
        out = tmp_path / f"threads-{threads}"
        report = run_chunks(SMALL, out, progress=False)
        assert report.chunks_run == SMALL.chunks
        records = [json.loads(line) for line in (out / "chunks.jsonl").read_text().splitlines()]
        assert sorted(r["chunk"] for r in records) == list(range(SMALL.chunks))
        tables.append(read_results(out))
    assert tables[1].equals(tables[0])


def test_a_study_stopped_by_sigint_and_resumed_writes_what_an_uninterrupted_one_does(tmp_path):
    options = ["--runs", "36", "--chunk-size", "2", "--seed", "11", "--diagram-every", "0", "--no-progress"]
    assert main(["study", *options, "--out", str(tmp_path / "whole")]) == 0
    proc = _cli(*options, "--out", str(tmp_path / "stopped"))
    deadline = time.monotonic() + 120
    while len(completed_chunks(tmp_path / "stopped")) < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    # frozen at once, so that the study cannot finish while the signal is on its way; the signal is delivered
    # when it continues, before it runs another line of its own
    proc.send_signal(signal.SIGSTOP)
    proc.send_signal(signal.SIGINT)
    proc.send_signal(signal.SIGCONT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.splitlines() == ["error: interrupted: stopped by Ctrl-C"], err
    done = completed_chunks(tmp_path / "stopped")
    assert 2 <= len(done) < 18 and not (tmp_path / "stopped" / "study.md").exists()
    assert not [p for p in (tmp_path / "stopped" / "results.parquet").rglob(".*")]
    kept = {p: p.stat().st_mtime_ns for c in done for p in chunk_files(tmp_path / "stopped", c)}
    assert main(["study", *options, "--out", str(tmp_path / "stopped"), "--resume"]) == 0
    assert read_results(tmp_path / "stopped").equals(read_results(tmp_path / "whole"))
    assert {p: p.stat().st_mtime_ns for p in kept} == kept  # the finished chunks were kept, not rewritten


def test_ctrl_c_to_the_whole_process_group_of_a_local_cluster_study_is_one_line(tmp_path):
    # A terminal's Ctrl-C reaches the workers too: they ignore it and the client closes the cluster.
    out = tmp_path / "s"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "irb_drake.cli",
            "study",
            "--runs",
            "400",
            "--chunk-size",
            "20",
            "--diagram-every",
            "0",
            "--workers",
            "2",
            "--out",
            str(out),
            "--no-progress",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    while len(completed_chunks(out)) < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err == "error: interrupted: stopped by Ctrl-C\n", err


def test_every_logger_dask_configures_is_silenced_children_with_their_own_level_included():
    # Dask's config gives distributed.client and tornado.application their own levels; a Ctrl-C that lands
    # while the client waits makes both write to the terminal unless they are silenced by name.
    probe = (
        "import logging, distributed\n"
        "from irb_drake.montecarlo.dask_cluster import quiet_dask\n"
        "names = ['distributed', 'distributed.client', 'tornado.application', 'distributed.worker']\n"
        "print([logging.getLogger(n).isEnabledFor(logging.ERROR) for n in names])\n"
        "quiet_dask()\n"
        "print([logging.getLogger(n).isEnabledFor(logging.ERROR) for n in names])\n"
    )
    before, after = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert before == "[True, True, True, True]" and after == "[False, False, False, False]"


def test_bad_and_unreachable_schedulers_are_one_line_and_exit_2(capsys, tmp_path):
    assert main(["study", "--runs", "2", "--scheduler", "nonsense", "--out", str(tmp_path / "a")]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "error: --scheduler: must be tcp://HOST:PORT with a port in 1..65535, got 'nonsense'"
    ]
    assert not (tmp_path / "a").exists()
    address = f"tcp://127.0.0.1:{free_port()}"  # loopback, where nothing listens
    start = time.monotonic()
    code = main(
        ["study", "--runs", "2", "--scheduler", address, "--connect-timeout", "1", "--out", str(tmp_path / "b")]
    )
    elapsed = time.monotonic() - start
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith(f"error: --scheduler: no Dask scheduler answered at '{address}' within 1 s"), err
    assert elapsed < 30
    assert main(["study", "--workers", "2", "--scheduler", address]) == 2
    assert capsys.readouterr().err.startswith("error: --workers: give --workers or --scheduler, not both")


def test_resume_refuses_another_study_or_none_and_out_refuses_a_full_folder(capsys, tmp_path):
    out = str(tmp_path / "s")
    assert (
        main(["study", "--runs", "2", "--chunk-size", "1", "--diagram-every", "0", "--out", out, "--no-progress"]) == 0
    )
    capsys.readouterr()
    assert main(["study", "--runs", "3", "--chunk-size", "1", "--out", out, "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --resume: ") and "holds another study (its runs, " in err, err
    assert main(["study", "--runs", "2", "--out", str(tmp_path / "none"), "--resume"]) == 2
    assert "holds no study to resume" in capsys.readouterr().err
    assert main(["study", "--runs", "2", "--out", out]) == 2
    assert "exists and is not empty; --force replaces it whole" in capsys.readouterr().err
    assert main(["study", "--runs", "0", "--out", str(tmp_path / "z")]) == 2
    assert capsys.readouterr().err.startswith("error: --runs: ")


def test_the_report_states_the_datasets_counts(tmp_path, capsys):
    out = tmp_path / "s"
    args = ["study", "--runs", "12", "--chunk-size", "4", "--diagram-every", "6", "--out", str(out), "--no-progress"]
    assert main(args) == 0
    table = read_results(out)
    text = (out / "study.md").read_text()
    diagram_rows = int(np.sum(table["engine"].to_numpy(zero_copy_only=False) == "diagram"))
    assert f"12 runs of the {IRB2000.name} with the batch engine, each with {len(BATCH)} schemes" in text
    assert f"{table.num_rows - diagram_rows} simulations" in text
    assert f"({table.num_rows} rows here)" in text
    for name in SCHEMA.names:
        assert f"| `{name}` |" in text
    assert (out / "figures" / "study_ecdf.png").stat().st_size > 10_000
