"""A study folder is the study and nothing else: ``--force`` keeps the old study until the new one is complete,
``--resume`` refuses what is not its chunks and runs a wrong chunk again, bad manifests are one line.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from irb_drake.cli import main
from irb_drake.montecarlo.cli_options import DEFAULT_PARAMETERS
from irb_drake.montecarlo.dataset import chunk_path, completed_chunks, read_results, read_runs, runs_path
from irb_drake.montecarlo.execution import run_chunks
from irb_drake.montecarlo.study import prepare_out_dir, run_study
from irb_drake.montecarlo.study_spec import StudySpec
from tests.io.test_output_places import snapshot

STUDY = ["study", "--runs", "6", "--chunk-size", "2", "--diagram-every", "0", "--no-progress"]


@pytest.fixture(scope="module")
def finished_study(tmp_path_factory) -> Path:
    """A finished study of :data:`STUDY`, made once for the module's tests, which work on copies of it."""
    out = tmp_path_factory.mktemp("study") / "s"
    assert main([*STUDY, "--out", str(out)]) == 0
    return out


@pytest.fixture
def study_folder(tmp_path, finished_study) -> Path:
    """A copy of :func:`finished_study` of this test's own."""
    import shutil

    return Path(shutil.copytree(finished_study, tmp_path / "s"))


# --- a study's folder ------------------------------------------------------------------------------------


def test_study_force_keeps_the_old_study_until_the_new_one_is_complete(tmp_path, study_folder, capsys):
    out = study_folder
    old = snapshot(out)
    spec = StudySpec(
        seed=1, runs=6, chunk_size=2, parameters=DEFAULT_PARAMETERS, batch_schemes=("dls",), diagram_every=0
    )
    place = prepare_out_dir(out, spec, resume=False, force=True, owned=False)

    def interrupt(chunk, client):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(spec, place, machine={"cpu": "x", "cores": 1}, progress=False, on_chunk=interrupt)
    assert snapshot(out) == old and sorted(p.name for p in tmp_path.iterdir()) == ["s"]
    place = prepare_out_dir(out, spec, resume=False, force=True, owned=False)
    run_study(spec, place, machine={"cpu": "x", "cores": 1}, progress=False)
    assert read_results(out)["study_seed"].to_pylist() == [1] * 6
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]


@pytest.mark.parametrize(
    "name",
    [
        "chunk-000099.parquet",
        "scheme=dls/000000/chunk-000099.parquet",
        "scheme=dls/000000/chunk-abc.parquet",
        "scheme=other/000000/chunk-000000.parquet",
        "scheme=dls/notes.txt",
        "notes.txt",
    ],
)
def test_resume_refuses_files_that_are_not_the_studys_chunks(study_folder, capsys, name):
    out = study_folder
    (out / "results.parquet" / name).parent.mkdir(parents=True, exist_ok=True)
    (out / "results.parquet" / name).write_bytes(chunk_path(out, 0, "dls").read_bytes())
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --resume: ") and "which is not a file of this study" in err[0]
    assert "remove it" in err[0]


def test_resume_runs_a_corrupt_or_wrong_chunk_again_and_removes_temporary_files(study_folder, capsys):
    out = study_folder
    whole = read_results(out)
    chunk_path(out, 0, "dls").write_bytes(b"PAR1 not a parquet file")
    table = pq.read_table(chunk_path(out, 1, "dls"))
    pq.write_table(table.slice(0, 1), chunk_path(out, 1, "dls"))  # a readable chunk with rows missing
    temporary = chunk_path(out, 2, "dls").parent / ".chunk-000002.k3x9a1b2.tmp.parquet"
    temporary.write_bytes(b"half")
    runs = read_runs(out)
    runs_path(out, 2).write_bytes(b"PAR1 not a parquet file")  # the runs' own table
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("note: results.parquet/scheme=dls/000000/chunk-000000.parquet cannot be read")
    assert err[0].endswith("it is run again")
    second = "results.parquet/scheme=dls/000000/chunk-000001.parquet"
    assert err[1] == f"note: {second} has 1 rows, not {table.num_rows}: it is run again"
    assert err[2].startswith("note: runs.parquet/000000/chunk-000002.parquet cannot be read")
    assert err[3] == "note: removed 1 unfinished chunk file of an interrupted run"
    assert not temporary.exists() and read_results(out).equals(whole) and read_runs(out).equals(runs)


def test_resume_removes_an_unfinished_common_metadata_file(study_folder, capsys):
    """Fails before the fix: the temporary of ``_common_metadata`` was refused as a file of the user's."""
    out = study_folder
    temporary = out / "results.parquet" / "._common_metadata.k3x9a1b2.tmp"
    temporary.write_bytes(b"half")
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 0
    assert "note: removed an unfinished _common_metadata of an interrupted run" in capsys.readouterr().err
    assert not temporary.exists() and (out / "results.parquet" / "_common_metadata").is_file()


@pytest.mark.parametrize(
    ("file", "text"),
    [("study.json", "[]"), ("study.json", '{"schema_version": 2}'), ("executions.json", "{")],
)
def test_bad_manifests_are_one_line_and_exit_2(study_folder, capsys, file, text):
    out = study_folder
    (out / file).write_text(text)
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --resume: "), err


def test_a_manifest_with_an_unknown_parameter_is_one_line(study_folder, capsys):
    import json

    out = study_folder
    data = json.loads((out / "study.json").read_text())
    data["parameters"]["colour"] = "red"
    (out / "study.json").write_text(json.dumps(data))
    capsys.readouterr()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 2
    assert capsys.readouterr().err.startswith("error: --resume: ")


def test_a_study_of_ten_billion_chunks_starts_without_listing_them(tmp_path):
    spec = StudySpec(
        seed=0, runs=10**10, chunk_size=1, parameters=DEFAULT_PARAMETERS, batch_schemes=("dls",), diagram_every=0
    )
    seen = []

    def stop_after_two(chunk, client):
        seen.append(chunk)
        if len(seen) == 2:
            raise KeyboardInterrupt

    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_chunks(spec, tmp_path / "s", progress=False, on_chunk=stop_after_two)
    # chunks run side by side, one per core, in order, and finish in any order: the first two to finish are among the
    # first that started, and those under way at the interrupt are recorded too (listing 10^10 would take hours)
    assert len(seen) >= 2 and len(set(seen)) == len(seen) and set(seen) <= set(range(2 + os.cpu_count()))
    assert time.monotonic() - start < 120
    assert completed_chunks(tmp_path / "s", spec) == set(seen)
