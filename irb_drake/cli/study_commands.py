"""The study's commands: ``study``, ``study-report``, ``study-verify``, ``study-scale``."""

from __future__ import annotations

import sys
from pathlib import Path

from irb_drake.cli.exit_codes import EXIT_FAILED, EXIT_SCHEDULER_LOST
from irb_drake.cli.options import docs_dir
from irb_drake.cli.terminal import written
from irb_drake.errors import InputError
from irb_drake.io.outputs import (
    check_output_file,
    text_writer,
    write_file,
)
from irb_drake.io.validation import check_integer, check_number


def cmd_study(args) -> int:
    from irb_drake.io.machine import machine_description
    from irb_drake.montecarlo.cli_options import study_spec, unavailable_diagram_schemes
    from irb_drake.montecarlo.dask_cluster import SchedulerLost, check_scheduler_address
    from irb_drake.montecarlo.study import prepare_out_dir, run_study

    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers", "give --workers or --scheduler, not both")
    workers = check_integer("--workers", args.workers, minimum=1, maximum=1024) if args.workers is not None else None
    scheduler = check_scheduler_address(args.scheduler) if args.scheduler is not None else None
    timeout = check_number("--connect-timeout", args.connect_timeout, minimum=0.1, maximum=3600.0, unit="s")
    wait = check_number("--wait-for-workers", args.wait_for_workers, minimum=0.1, maximum=86400.0, unit="s")
    spec = study_spec(args)
    docs = docs_dir(args)
    owned = args.out is None
    out_dir = Path("runs") / "study" if owned else Path(args.out)
    machine = machine_description()  # before the folder is made: what runs between the two is only the notes
    place = prepare_out_dir(out_dir, spec, resume=args.resume, force=args.force, owned=owned, command=args.command_line)
    for note in place.notes:
        print(note, file=sys.stderr)
    try:
        result = run_study(
            spec,
            place,
            machine=machine,
            workers=workers,
            scheduler=scheduler,
            connect_timeout_s=timeout,
            wait_for_workers_s=wait,
            docs=docs,
            progress=not args.no_progress,
            command=args.command_line,
        )
    except SchedulerLost as err:
        print(f"error: --scheduler: {err}", file=sys.stderr)
        return EXIT_SCHEDULER_LOST
    if spec.diagram_every and spec.robot is None:
        for name, why in unavailable_diagram_schemes().items():
            if name not in spec.diagram_schemes:
                print(
                    f"note: {name} is left out of the Diagram subsample: its library cannot be loaded ({why})",
                    file=sys.stderr,
                )
    if spec.robot is not None:
        from irb_drake.montecarlo.arm_trajectories import KIND_PROBE_DRAWS, lacking_kinds

        for kind in lacking_kinds(spec.kinds):
            print(
                f"note: no {kind} singularity of the arm was found within its joint ranges in "
                f"{KIND_PROBE_DRAWS} draws: its runs are left out",
                file=sys.stderr,
            )
    e = result.execution
    print(
        f"study: {spec.runs} runs, {result.rows} rows; this invocation ran {e.chunks_run} chunks ({e.runs_run} runs) "
        f"{e.where} in {e.wall_s:.1f} s ({e.runs_per_s:.1f} runs/s)"
    )
    print(written(result.files))
    return 0


def cmd_study_report(args) -> int:
    from irb_drake.montecarlo.study import rebuild_report

    print(written(rebuild_report(Path(args.dir), args.command_line)))
    return 0


def cmd_study_verify(args) -> int:
    from irb_drake.montecarlo.study import open_study
    from irb_drake.montecarlo.verify import verify_study

    spec = open_study(Path(args.dir), "DIR")
    problems = verify_study(Path(args.dir), spec)
    for problem in problems:
        print(f"{args.dir}: {problem}")
    if problems:
        print(f"study-verify: {len(problems)} problem{'s' * (len(problems) > 1)} in {args.dir}", file=sys.stderr)
        return EXIT_FAILED
    print(f"study-verify: {args.dir} verifies: {spec.chunks} chunks, each file with its rows and SHA-256 as recorded")
    return 0


def cmd_study_scale(args) -> int:
    from irb_drake.io.machine import machine_description
    from irb_drake.montecarlo.cli_options import study_spec
    from irb_drake.montecarlo.scale import measure_scale, scale_markdown

    spec = study_spec(args)
    nodes = check_integer("--cluster-nodes", args.cluster_nodes, minimum=1, maximum=1_000_000)
    markdown = check_output_file("--markdown", args.markdown, suffixes=(".md",)) if args.markdown else None
    repeats = check_integer("--repeats", args.repeats, minimum=1, maximum=100)
    report_runs = check_integer("--report-runs", args.report_runs, minimum=1, maximum=10**9)
    r = measure_scale(spec, cluster_nodes=nodes, repeats=repeats, report_runs=report_runs)
    for name, m in r["measured"].items():
        print(
            f"  {name}: {m['runs']} runs in {m['wall_s']:.1f} s after {m['startup_s']:.1f} s of start, "
            f"{m['runs_per_s']:.1f} runs/s (median of {repeats}; {m['runs_per_s_least']:.1f} to "
            f"{m['runs_per_s_most']:.1f})"
        )
    memory = r["report_memory"]
    print(f"  report of {memory['runs']} runs: peak memory {memory['peak_rss_bytes'] / 1e9:.2f} GB")
    for runs, p in r["projections"].items():
        print(
            f"  {int(runs):.0e} runs: {p['hours_on_this_machine']:.1f} h here, "
            f"{p['hours_on_cluster']:.2f} h on {nodes} such machines, {p['dataset_gb']:.2f} GB"
        )
    if markdown is not None:
        write_file(markdown, text_writer(scale_markdown(r, machine_description(), args.command_line)))
        print(f"wrote {markdown}")
    if not r["identical_datasets"]:
        print("error: study-scale: the three datasets differ", file=sys.stderr)
        return EXIT_FAILED
    return 0
