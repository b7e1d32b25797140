"""The study at cluster scale: runs that do not depend on the chunking, workers that write their own chunks, the
dataset's types and provenance, the report's exact intervals and the command it names.

Oracles: the same study computed with other chunk sizes and in process; the workers' own process ids; the
installed packages' versions (importlib.metadata); the binomial probabilities summed term by term with
``math.comb``; SHA-256 of the files as they lie on disk.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import os
from dataclasses import replace
from importlib.metadata import version
from pathlib import Path

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest

import irb_drake.montecarlo.dask_cluster
import irb_drake.montecarlo.execution
from irb_drake.cli import main
from irb_drake.montecarlo.cli_options import DEFAULT_PARAMETERS
from irb_drake.montecarlo.dataset import METADATA_KEY, chunk_path, completed_chunks, read_results, read_runs
from irb_drake.montecarlo.dataset_schema import COMMON_SCHEMA, PLAIN_SCHEMA, SCHEMA, sorted_rows
from irb_drake.montecarlo.execution import run_chunks
from irb_drake.montecarlo.manifest import write_manifest
from irb_drake.montecarlo.statistics import CONFIDENCE, quantile_interval, quantile_ranks
from irb_drake.montecarlo.study_spec import StudySpec
from irb_drake.schemes.catalog import SCHEMES

BATCH = ("dls", "wdls", "pinv")


def spec_of(chunk_size: int, runs: int = 12, **changes) -> StudySpec:
    return StudySpec(
        seed=5,
        runs=runs,
        chunk_size=chunk_size,
        parameters=DEFAULT_PARAMETERS,
        batch_schemes=BATCH,
        diagram_every=0,
        **changes,
    )


def test_a_run_is_the_same_whatever_the_chunk_size(tmp_path):
    """Run r draws from default_rng([seed, r]): chunks of 3 and of 4 give the same rows, but for the chunk index."""
    tables = {}
    for size in (3, 4):
        spec = spec_of(size)
        write_manifest(tmp_path / str(size), spec)
        run_chunks(spec, tmp_path / str(size), progress=False)
        tables[size] = read_results(tmp_path / str(size), spec)
    assert tables[3].num_rows == 12 * len(BATCH)
    assert tables[3].drop_columns(["chunk"]).equals(tables[4].drop_columns(["chunk"]))
    assert tables[3]["chunk"].to_pylist() != tables[4]["chunk"].to_pylist()


def test_two_workers_write_their_own_chunks_and_the_client_records_them(tmp_path):
    """A local cluster of two worker processes: every chunk file was written by a worker (its process id in the
    file's metadata), both workers wrote, and the client's record of each file matches it on disk."""
    spec = spec_of(2, runs=16)
    out = tmp_path / "cluster"
    write_manifest(out, spec)
    pids: dict = {}

    def workers_pids(chunk, client):
        pids.update(client.run(os.getpid))

    run_chunks(spec, out, workers=2, progress=False, on_chunk=workers_pids)
    writers = set()
    for chunk in range(spec.chunks):
        for scheme in BATCH:
            record = json.loads(pq.read_metadata(chunk_path(out, chunk, scheme)).metadata[METADATA_KEY.encode()])
            writers.add(int(record["provenance"]["written_by"].rsplit(":", 1)[1]))
            assert record["chunk"] == chunk
    assert writers <= set(pids.values()) and len(writers) == 2 and os.getpid() not in writers
    records = [json.loads(line) for line in (out / "chunks.jsonl").read_text().splitlines()]
    assert sorted(r["chunk"] for r in records) == list(range(spec.chunks))
    for r in records:
        for f in r["files"]:
            data = (out / f["path"]).read_bytes()
            assert hashlib.sha256(data).hexdigest() == f["sha256"]
            assert pq.read_metadata(out / f["path"]).num_rows == f["rows"] == spec.chunk_runs(r["chunk"])
    in_process = tmp_path / "here"
    write_manifest(in_process, spec)
    run_chunks(spec, in_process, progress=False)
    assert read_results(out, spec).equals(read_results(in_process, spec))


def test_workers_of_another_version_are_refused_in_one_line(tmp_path, capsys, monkeypatch):
    other = {**irb_drake.montecarlo.execution.build_identity(), "version": "0.0.0-other"}
    for module in (irb_drake.montecarlo.execution, irb_drake.montecarlo.dask_cluster):  # the client's identity
        monkeypatch.setattr(module, "build_identity", lambda: other)
    out = tmp_path / "s"
    code = main(
        [
            "study",
            "--runs",
            "4",
            "--chunk-size",
            "2",
            "--diagram-every",
            "0",
            "--workers",
            "1",
            "--no-progress",
            "--out",
            str(out),
        ]
    )
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: --scheduler: the worker "), err
    assert "runs irb-drake" in err[0] and "0.0.0-other" in err[0]
    assert not out.exists()


def test_the_dataset_is_typed_partitioned_and_carries_its_provenance(tmp_path):
    out = tmp_path / "s"
    assert (
        main(["study", "--runs", "6", "--chunk-size", "3", "--diagram-every", "1", "--no-progress", "--out", str(out)])
        == 0
    )
    root = out / "results.parquet"
    assert {p.name for p in root.iterdir()} >= {"_common_metadata", "scheme=dls", "scheme=wdls"}
    common = pq.read_schema(root / "_common_metadata")
    assert common.remove_metadata().equals(COMMON_SCHEMA.remove_metadata())
    as_read = ds.dataset(root, format="parquet", partitioning="hive", schema=common).to_table()  # its schema serves
    assert sorted_rows(as_read.cast(PLAIN_SCHEMA).cast(SCHEMA)).equals(read_results(out))
    record = json.loads(common.metadata[METADATA_KEY.encode()])
    made = record["provenance"]
    assert made["package_version"] == version("irb-drake")
    for name in ("numpy", "pyarrow", "dask", "duckdb"):
        assert made["libraries"][name] == version(name)
    assert datetime.datetime.fromisoformat(made["created_utc"]).tzinfo is not None
    assert record["study"]["runs"] == 6 and record["study"]["parameters"]["epsilon"] == DEFAULT_PARAMETERS.epsilon
    manifest = json.loads((out / "study.json").read_text())
    assert manifest["provenance"]["package_version"] == made["package_version"]
    table = read_results(out)
    assert pa.types.is_dictionary(table.schema.field("kind").type)
    assert pa.types.is_dictionary(table.schema.field("scheme").type)
    assert table.schema.field("estimate_misses").type == pa.int32()
    assert table.schema.field("faulted").type == pa.bool_()
    by_scheme = {}
    for row in table.select(["scheme", "lambda_max", "w_min", "epsilon", "faulted"]).to_pylist():
        by_scheme.setdefault(row["scheme"], []).append(row)
    for row in by_scheme["drake-diffik"]:  # Drake's QP has no damping, no weighting and no estimate
        assert row["lambda_max"] is None and row["w_min"] is None and row["epsilon"] is None
        assert row["faulted"] is None
    assert {r["w_min"] for r in by_scheme["dls"]} == {None}
    assert {r["w_min"] for r in by_scheme["wdls"]} == {DEFAULT_PARAMETERS.w_min}
    assert {r["lambda_max"] for r in by_scheme["pinv"]} == {0.0}
    assert set(SCHEMES) >= set(by_scheme)


def _binomial_below(n: int, p: float, k: int) -> float:
    """P(B < k) for B ~ Binomial(n, p), term by term."""
    return math.fsum(math.comb(n, j) * p**j * (1 - p) ** (n - j) for j in range(0, min(k, n + 1)))


@pytest.mark.parametrize("p", [0.5, 0.9, 0.99])
def test_the_quantile_intervals_cover_at_their_level_exactly_and_say_na_where_they_cannot(p):
    """For every n up to 400: the coverage P(X_(l) <= x_p <= X_(u)) = P(l <= B < u), summed exactly, is at least
    the level; each bound is the tightest that keeps its side's error within (1 - level) / 2; a side is n/a
    exactly where no order statistic can bound it."""
    alpha = (1 - CONFIDENCE) / 2
    for n in range(1, 401):
        estimate, lo, hi = quantile_ranks(n, p)
        assert estimate == max(1, math.ceil(n * p - 1e-12))
        if lo is None:
            assert _binomial_below(n, p, 1) > alpha  # even X_(1) is above x_p too often
        else:
            assert _binomial_below(n, p, lo) <= alpha
            assert lo == n or _binomial_below(n, p, lo + 1) > alpha
        if hi is None:
            assert 1 - _binomial_below(n, p, n) > alpha  # even X_(n) is below x_p too often
        else:
            assert 1 - _binomial_below(n, p, hi) <= alpha
            assert hi == 1 or 1 - _binomial_below(n, p, hi - 1) > alpha
        if lo is not None and hi is not None:
            assert _binomial_below(n, p, hi) - _binomial_below(n, p, lo) >= CONFIDENCE - 1e-12


def test_small_samples_print_na_not_a_point_interval():
    """The 99th percentile of 6 values has no upper bound at 95%: it is n/a, not the sample maximum."""
    estimate, lo, hi = quantile_interval([3.0, 1.0, 2.0, 6.0, 5.0, 4.0], 0.99)
    assert estimate == 6.0 and lo == 5.0 and math.isnan(hi)
    assert quantile_interval([1.0, 2.0], 0.5)[0] == 1.0  # the lower median, as the report states


def test_the_report_names_the_command_that_ran_and_n_in_its_cells(tmp_path):
    out = tmp_path / "s"
    args = ["study", "--runs", "12", "--chunk-size", "6", "--diagram-every", "0", "--no-progress", "--out", str(out)]
    assert main(args) == 0
    text = (out / "study.md").read_text()
    assert f"Generated by `irb-drake {' '.join(args)}`." in text
    assert "--docs" not in text.splitlines()[2]
    table_rows = [line for line in text.splitlines() if line.startswith("| paper: DLS")]
    assert table_rows and ", n = 12" in table_rows[0]


def test_progress_advances_within_a_chunk(tmp_path, capsys):
    """A one-chunk study in process reports progress as its schemes finish, not only at its end."""
    spec = replace(spec_of(12), batch_schemes=BATCH)
    write_manifest(tmp_path / "s", spec)
    run_chunks(spec, tmp_path / "s", progress=True)
    lines = capsys.readouterr().err.splitlines()
    counts = [int(line.split("] ")[1].split("/")[0]) for line in lines if line.startswith("study [")]
    assert len(counts) >= 3 and counts[-1] == 12 and counts[0] < 12


def test_completed_chunks_need_every_schemes_file(tmp_path):
    spec = spec_of(3)
    write_manifest(tmp_path / "s", spec)
    run_chunks(spec, tmp_path / "s", progress=False)
    chunk_path(tmp_path / "s", 1, "wdls").unlink()
    assert completed_chunks(tmp_path / "s", spec) == {0, 2, 3}
    assert Path(chunk_path(tmp_path / "s", 1, "dls")).is_file()


def test_positions_and_warm_started_singular_values_along_runs_match_lapack():
    """Along batch runs through the wrist singularity: the positions are the closed form's, the singular values of J
    and of W J (each SVD started from the previous sample's vectors) are LAPACK's of the same matrices."""
    import numpy as np

    from irb_drake.control.weighting import weighted_jacobians
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.loop.batch import simulate_batch
    from irb_drake.loop.trajectory_measures import trajectory_measures
    from irb_drake.model.kinematics import IRB2000_KINEMATICS, kinematics

    cases = [BUILTIN_CASES["traj1-wdls"], BUILTIN_CASES["traj1-dls"]]
    logs = simulate_batch([cases[0]] * 2, record=("q", "wrist_weight")).logs
    q, w = logs["q"], logs["wrist_weight"]
    positions, ends, sigma, tracked = trajectory_measures(IRB2000_KINEMATICS, q, w)
    k = kinematics(q)
    np.testing.assert_allclose(positions, k.p_m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ends, k.R[:, [0, -1]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(sigma, np.linalg.svd(k.J, compute_uv=False), rtol=0, atol=1e-11)
    lapack_w = np.linalg.svd(weighted_jacobians(k.J, w), compute_uv=False)
    np.testing.assert_allclose(tracked, lapack_w, rtol=0, atol=1e-11)
    assert sigma[..., 5].min() < 1e-3  # the runs do pass close to the singularity
    _, _, plain, none = trajectory_measures(IRB2000_KINEMATICS, q)
    assert none is None and np.array_equal(plain, sigma)


def _ur5_robot_file(tmp_path: Path) -> Path:
    from tests.arms import UR5

    path = tmp_path / "ur5.toml"
    path.write_text(f'[robot]\nmodel = "{UR5}"\nend_effector_frame = "tool0"\nbase_frame = "base_link"\n')
    return path


def test_a_study_of_another_arm_finds_its_singular_configurations_numerically(tmp_path):
    """A UR5 (example-robot-data) study: every kind in turn; each singular run's q_s has sigma6 below the threshold
    by Drake's own Jacobian; each run starts on its line, at the orientation of q_s, the line's middle at q_s."""
    import numpy as np
    from pydrake.multibody.tree import JacobianWrtVariable

    from irb_drake.montecarlo.arm_trajectories import ARM_KINDS, SINGULAR_KINDS, SINGULAR_SIGMA
    from tests.arms import UR5, plant_of, pose

    out = tmp_path / "s"
    assert (
        main(
            [
                "study",
                "--robot",
                str(_ur5_robot_file(tmp_path)),
                "--runs",
                "5",
                "--chunk-size",
                "3",
                "--no-progress",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    table = read_results(out)
    rows = [r for r in table.to_pylist() if r["scheme"] == "dls"]
    assert [r["kind"] for r in rows] == list(ARM_KINDS)  # the UR5 has every kind
    assert set(table["engine"].to_pylist()) == {"batch"}
    plant = plant_of(UR5)
    context = plant.CreateDefaultContext()
    drawn = {r["run"]: r for r in read_runs(out).to_pylist()}
    for r in rows:
        run = drawn[r["run"]]
        q_s, q0, dp = np.array(run["q_singular_rad"]), np.array(run["q0_rad"]), np.array(run["dp_m"])
        plant.SetPositions(context, q_s)
        J = plant.CalcJacobianSpatialVelocity(
            context,
            JacobianWrtVariable.kV,
            plant.GetFrameByName("tool0"),
            np.zeros(3),
            plant.world_frame(),
            plant.world_frame(),
        )
        sigma6 = np.linalg.svd(J, compute_uv=False)[-1]
        if r["kind"] in SINGULAR_KINDS:
            assert sigma6 < SINGULAR_SIGMA
        X_s, X_0 = pose(plant, "tool0", q_s), pose(plant, "tool0", q0)
        np.testing.assert_allclose(X_0.translation() + dp / 2, X_s.translation(), atol=1e-8)
        np.testing.assert_allclose(X_0.rotation().matrix(), X_s.rotation().matrix(), atol=1e-8)
        assert r["min_sigma6"] > 0 and r["peak_speed_fraction"] <= 1 + 1e-9
    text = (out / "study.md").read_text()
    assert "runs of the ur5_robot" in text and "The arm has every kind" in text
    assert all(f"| {kind} |" in text for kind in ARM_KINDS)


def test_a_bad_robot_file_is_one_line(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    path.write_text('[robot]\nmodel = "nowhere.urdf"\nend_effector_frame = "tool0"\n')
    code = main(["study", "--robot", str(path), "--runs", "3", "--out", str(tmp_path / "s"), "--no-progress"])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: --robot: robot.base_frame: "), err
    assert not (tmp_path / "s").exists()


def test_an_arm_that_is_not_one_serial_chain_is_one_line(tmp_path, capsys):
    """Fails before the fix: the Panda with its fingers (9 joints, not one chain to the hand) reached the compiled
    drawing, which read the missing compiled arm (a segmentation fault).  The fingers are listed: by default the
    Panda's joints are those of its arm."""
    from tests.arms import PANDA

    path = tmp_path / "panda.toml"
    joints = [f"panda_joint{i}" for i in range(1, 8)] + ["panda_finger_joint1", "panda_finger_joint2"]
    path.write_text(
        f'[robot]\nmodel = "{PANDA}"\nend_effector_frame = "panda_hand"\nbase_frame = "panda_link0"\n'
        f"joints = {joints!r}\n".replace("'", '"')
    )
    code = main(["study", "--robot", str(path), "--runs", "3", "--out", str(tmp_path / "s"), "--no-progress"])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and err == [
        "error: --robot: the study runs serial chains only: MultibodyPlant: the controlled joints are not one serial "
        "chain to the end effector"
    ], err
    assert not (tmp_path / "s").exists()


def test_the_compiled_searches_refuse_a_missing_arm():
    import numpy as np

    from irb_drake.montecarlo.arm_lines import follow_line, singular_search

    q = np.zeros(6)
    with pytest.raises(ValueError, match="a compiled arm is needed"):
        singular_search(q, np.zeros((1, 6), np.int64), q - 1, q + 1, None, 0.8, 9, 1e-3)
    with pytest.raises(ValueError, match="a compiled arm is needed"):
        follow_line(q, np.eye(3), np.zeros(3), np.ones(3), None, 10, 30, 1e-4, 1e-10)


@pytest.mark.parametrize("selection", ["quantile_disc", "bucket counts"])
def test_the_reports_order_statistics_are_numpys_of_the_same_rows(tmp_path, monkeypatch, selection):
    """duckdb's quantile_disc at the fractions the report asks for gives exactly the order statistics of the
    rank it wants: the same as sorting the rows with numpy, for every scheme and kind, at the median and the tail.
    So does the bucket-counting selection of groups too large to hold (forced here on groups of more than 3 values,
    in 4 buckets a pass, so that it narrows several times and meets ties: many runs peak at exactly 1)."""
    import numpy as np

    from irb_drake.montecarlo import study_query
    from irb_drake.montecarlo.dataset import dataset_files
    from irb_drake.montecarlo.study_query import StudyQuery

    if selection == "bucket counts":
        monkeypatch.setattr(study_query, "EXACT_GROUP_VALUES", 3)
        monkeypatch.setattr(study_query, "SELECTION_BUCKETS", 4)
    spec = spec_of(5, runs=40)
    write_manifest(tmp_path / "s", spec)
    run_chunks(spec, tmp_path / "s", progress=False)
    table = read_results(tmp_path / "s", spec)
    query = StudyQuery(dataset_files(tmp_path / "s", spec), tmp_path)
    schemes = table["scheme"].to_pylist()
    kinds = table["kind"].to_pylist()
    for column in ("peak_speed_fraction", "time_singular_s", "min_sigma6"):
        got = query.quantiles(column, ("scheme", "kind"), (0.5, 0.9))
        values = table[column].to_numpy()
        for (scheme, kind), (n, triples) in got.items():
            mine = values[[s == scheme and k == kind for s, k in zip(schemes, kinds, strict=True)]]
            assert n == len(mine) > 0
            for p, triple in zip((0.5, 0.9), triples, strict=True):
                np.testing.assert_array_equal(np.array(triple), np.array(quantile_interval(mine, p)))
        everything = np.sort(values)  # one group of all the rows, every rank
        ranks = list(range(1, len(everything) + 1))
        chosen = query.order_statistics(column, (), {(): (len(everything), ranks)})[()]
        np.testing.assert_array_equal(np.array([chosen[r] for r in ranks]), everything)
