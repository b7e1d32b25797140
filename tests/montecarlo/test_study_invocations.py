"""A study folder's guarantees: one invocation at a time, a ledger that covers its data, every invocation told."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from irb_drake.cli import main
from irb_drake.errors import InputError
from irb_drake.io.machine import machine_description
from irb_drake.io.outputs import write_tree
from irb_drake.montecarlo.chunk import run_chunk
from irb_drake.montecarlo.cli_options import DEFAULT_PARAMETERS
from irb_drake.montecarlo.dataset import completed_chunks, write_chunk
from irb_drake.montecarlo.ledger import chunk_file_records
from irb_drake.montecarlo.manifest import StudyGone, manifest_writer, read_manifest, read_study_id
from irb_drake.montecarlo.study import STUDY_CONTENTS, prepare_out_dir, run_study
from irb_drake.montecarlo.study_spec import StudySpec
from tests.montecarlo.conftest import STUDY

SPEC = StudySpec(
    seed=0, runs=8, chunk_size=2, parameters=DEFAULT_PARAMETERS, batch_schemes=("dls", "wdls"), diagram_every=0
)


def _ledger(out) -> list[dict]:
    return [json.loads(line) for line in (out / "chunks.jsonl").read_text().splitlines()]


def test_a_chunk_that_finishes_after_its_study_was_removed_writes_nothing(tmp_path):
    out = tmp_path / "s"
    write_tree(out, {"study.json": manifest_writer(SPEC)}, contents=STUDY_CONTENTS)
    study_id = read_study_id(out)
    tables = run_chunk(SPEC, 0)
    for path in sorted(out.iterdir(), reverse=True):
        path.unlink()
    out.rmdir()
    with pytest.raises(StudyGone):
        write_chunk(out, SPEC, 0, tables, study_id)
    assert not out.exists()  # not made again


def test_a_chunk_that_finishes_after_another_study_took_the_folder_writes_nothing_there(tmp_path):
    out = tmp_path / "s"
    write_tree(out, {"study.json": manifest_writer(SPEC)}, contents=STUDY_CONTENTS)
    old_id = read_study_id(out)
    (out / "study.json").write_text(json.dumps({**json.loads((out / "study.json").read_text()), "study_id": "new"}))
    with pytest.raises(StudyGone):
        write_chunk(out, SPEC, 0, run_chunk(SPEC, 0), old_id)
    assert sorted(p.name for p in out.iterdir()) == [".irb-drake", "study.json"]


def test_resume_records_the_chunks_that_finished_unrecorded_and_drops_duplicates(tmp_path, capsys, study):
    out = study
    records = {r["chunk"]: r for r in _ledger(out)}
    (out / "chunks.jsonl").write_text("".join(json.dumps(records[c]) + "\n" for c in (1, 1, 3)) + '{"chunk": 2, "fi')
    assert main([*STUDY, "--out", str(out), "--resume"]) == 0
    err = capsys.readouterr().err
    assert "note: recorded 2 chunks that finished after their invocation stopped" in err
    assert "note: dropped 1 record of chunks.jsonl" in err
    ledger, spec = _ledger(out), read_manifest(out)
    assert [r["chunk"] for r in ledger] == [0, 1, 2, 3]
    for record in ledger:  # each names the files as they are, and the first two as their task reported them
        assert record["files"] == chunk_file_records(out, spec, record["chunk"])
    assert ledger[1] == records[1] and ledger[3] == records[3]


_HOLD_LOCK = textwrap.dedent(
    """
    import sys, time
    from irb_drake.montecarlo.study import StudyLock
    lock = StudyLock(sys.argv[1], "--resume", "irb-drake study --resume (the other one)")
    print("held", flush=True)
    time.sleep(60)
    """
)


def test_a_second_invocation_on_a_study_in_use_is_refused_naming_the_holder(tmp_path, capsys, study):
    out = study
    holder = subprocess.Popen([sys.executable, "-c", _HOLD_LOCK, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert main([*STUDY, "--out", str(out), "--resume"]) == 2
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith("error: --resume: ") and "is in use by" in err[0], err
        assert "(the other one)" in err[0]
    finally:
        holder.kill()
        holder.wait()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 0  # a killed holder holds nothing


@pytest.mark.parametrize("change", ["no marker", "notes.txt", "mydata/"])
def test_resume_refuses_a_folder_the_tool_does_not_own(tmp_path, capsys, change, study):
    out = study
    if change == "no marker":
        (out / ".irb-drake").unlink()
    elif change == "notes.txt":
        (out / "notes.txt").write_text("mine")
    else:
        (out / "mydata").mkdir()
    assert main([*STUDY, "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --resume: ") and "is not an irb-drake output" in err[0], err
    assert (change != "notes.txt") or (out / "notes.txt").read_text() == "mine"


def test_an_interrupted_invocation_is_recorded_and_the_report_counts_every_invocation(tmp_path, capsys):
    out = tmp_path / "s"
    place = prepare_out_dir(out, SPEC, resume=False, force=False, owned=False, command="first")

    def stop(chunk, client):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(SPEC, place, machine=machine_description(), progress=False, on_chunk=stop, command="first")
    executions = json.loads((out / "executions.json").read_text())
    assert [e["status"] for e in executions] == ["interrupted"] and executions[0]["chunks_run"] >= 1
    place = prepare_out_dir(out, SPEC, resume=True, force=False, owned=False, command="second")
    run_study(SPEC, place, machine=machine_description(), progress=False, command="second")
    executions = json.loads((out / "executions.json").read_text())
    assert [(e["command"], e["status"]) for e in executions] == [("first", "interrupted"), ("second", "complete")]
    assert sum(e["chunks_run"] for e in executions) == SPEC.chunks
    report = (out / "study.md").read_text()
    assert "* Invocations: 2; the study's 4 chunks were computed by these:" in report
    assert "`first`, interrupted: " in report and "`second`: " in report


def _strict(text: str):
    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_the_records_are_strict_json_also_for_an_invocation_that_ran_no_chunk(tmp_path, capsys, study):
    out = study
    assert main([*STUDY, "--out", str(out), "--resume"]) == 0  # every chunk is done: this one runs none
    executions = _strict((out / "executions.json").read_text())
    assert executions[-1]["chunks_run"] == 0 and executions[-1]["first_chunk_start_s"] is None


@pytest.mark.parametrize("url", ["s3://bucket/study", "file:///tmp/study"])
def test_a_url_as_out_is_refused_in_one_line(tmp_path, capsys, url, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*STUDY, "--out", url]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: --out: ") and "is a URL" in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_a_study_built_beside_by_a_killed_force_is_cleaned_up_by_the_next(tmp_path, capsys, study):
    out = study
    left = tmp_path / ".s.new-study-0badcafe"
    write_tree(left, {"study.json": manifest_writer(SPEC)}, contents=STUDY_CONTENTS)
    assert main([*STUDY, "--out", str(out), "--force"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]
    assert completed_chunks(out, SPEC) == set(range(SPEC.chunks))


def test_a_study_in_use_is_not_replaced_by_force(tmp_path, capsys, study):
    out = study
    holder = subprocess.Popen([sys.executable, "-c", _HOLD_LOCK, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(InputError, match="is in use by"):
            prepare_out_dir(out, SPEC, resume=False, force=True, owned=False)
    finally:
        holder.kill()
        holder.wait()


def test_a_diagram_scheme_whose_library_is_missing_is_said_to_be_left_out(tmp_path, capsys):
    from irb_drake.montecarlo.cli_options import unavailable_diagram_schemes

    missing = unavailable_diagram_schemes()
    if not missing:
        pytest.skip("every Diagram scheme's library loads here")
    out = tmp_path / "s"
    assert (
        main(["study", "--runs", "3", "--chunk-size", "3", "--diagram-every", "1", "--no-progress", "--out", str(out)])
        == 0
    )
    err = capsys.readouterr().err
    for name in missing:
        assert f"note: {name} is left out of the Diagram subsample: its library cannot be loaded (" in err
        assert (
            f"`{name}`" in (out / "study.md").read_text().split("Left out of the Diagram subsample")[1].split("\n")[0]
        )


@pytest.mark.parametrize("step", ["start_execution", "read_ledger"])
def test_an_interrupt_at_a_new_studys_first_step_leaves_no_folder(tmp_path, monkeypatch, step):
    """Fails before the fix: the invocation's record and the ledger were read before the study's clean-up was in
    place, so a Ctrl-C there left a new folder with no chunk (which ``--resume`` then had to be told about)."""
    import irb_drake.montecarlo.study as study_module

    calls = []
    original = getattr(study_module, step)

    def interrupted(*args, **kwargs):  # Ctrl-C, once, at this step's first call
        calls.append(step)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    out = tmp_path / "s"
    place = prepare_out_dir(out, SPEC, resume=False, force=False, owned=False, command="irb-drake study")
    assert (out / "study.json").is_file()
    monkeypatch.setattr(study_module, step, interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_study(SPEC, place, machine=machine_description(), workers=None, progress=False)
    assert not out.exists()


@pytest.mark.parametrize("chunks_before", [0, 1])
def test_a_real_ctrl_c_is_recorded_and_a_new_study_without_chunks_removed(tmp_path, chunks_before):
    """Fails before the fix: the signal, recorded by the command's handler, was raised again by the first write of
    the clean-up (the invocation's record), so that neither the record nor the removal of an empty new study ran."""
    import os
    import signal

    from irb_drake import interrupts

    out = tmp_path / "s"
    place = prepare_out_dir(out, SPEC, resume=False, force=False, owned=False, command="first")

    def stop(chunk, client):
        if len(_ledger(out)) > chunks_before or not chunks_before:
            os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C, through the command's handler

    with interrupts.handled(), pytest.raises(KeyboardInterrupt):
        if chunks_before:
            run_study(SPEC, place, machine=machine_description(), progress=False, on_chunk=stop, command="first")
        else:
            import irb_drake.montecarlo.study as study_module

            def interrupted_run(*args, **kwargs):
                os.kill(os.getpid(), signal.SIGINT)
                raise AssertionError("the signal raises first")

            original, study_module.run_chunks = study_module.run_chunks, interrupted_run
            try:
                run_study(SPEC, place, machine=machine_description(), progress=False, command="first")
            finally:
                study_module.run_chunks = original
    if chunks_before:
        executions = json.loads((out / "executions.json").read_text())
        assert [e["status"] for e in executions] == ["interrupted"] and executions[0]["chunks_run"] >= 1
    else:
        assert not out.exists()
