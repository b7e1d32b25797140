"""The commands on one case: ``run``, ``reproduce``, ``diagram``, ``animate``, ``compare``, ``fit``,
``teleop``.
"""

from __future__ import annotations

import gc
import sys
from pathlib import Path

from irb_drake.cli.exit_codes import EXIT_FAILED
from irb_drake.cli.options import docs_dir, ik_parameters, output_dir
from irb_drake.cli.terminal import TerminalProgress, print_summary, written
from irb_drake.errors import InputError, quote
from irb_drake.io.outputs import (
    check_output_file,
    text_writer,
    write_into,
)
from irb_drake.io.validation import check_integer, check_number


def cmd_run(args) -> int:
    from irb_drake.io.cases import load_case
    from irb_drake.io.run_files import run_writers
    from irb_drake.sim.simulation import case_model, run_case
    from irb_drake.studies.paper_numbers import expected_outcome
    from irb_drake.viz.run_figure import plot_run

    case = load_case(args.case)
    out_dir = output_dir(args, Path("runs") / case.name)
    progress = TerminalProgress(case.name) if sys.stderr.isatty() else None
    try:
        result = run_case(case, progress=progress)
    finally:
        if progress is not None:
            progress.clear()
    model = case_model(case)
    writers = run_writers(result)
    if not args.no_figure:
        writers["run.png"] = lambda path: plot_run(
            result.logs, result.summary.joint_names, model.speed_limits_rad_s, f"{case.name}", path
        )
    files = out_dir.write(writers)
    summary = result.summary
    errors = (summary.final_translation_error_m, summary.final_orientation_error_rad)
    print_summary(summary, result.wall_time_s, expected_outcome(case, errors))
    print("  " + written(files))
    if result.summary.fault_count:
        print(f"error: run: {result.summary.fault_count} samples faulted (see above)", file=sys.stderr)
        return EXIT_FAILED
    return 0


def cmd_reproduce(args) -> int:
    from irb_drake.studies.reproduce import reproduce

    out_dir = output_dir(args, Path("runs") / "reproduce")
    reproduce(out_dir, docs_dir(args))
    return 0


def cmd_diagram(args) -> int:
    from irb_drake.viz.drawing import diagram_writers

    out_dir = output_dir(args, Path("runs") / "diagram")
    docs = docs_dir(args)
    writers, hint = diagram_writers()
    files = out_dir.write(writers)
    if docs is not None:
        files += write_into(docs, writers)
    print(written(files))
    if hint:
        print(hint)
    return 0


def cmd_animate(args) -> int:
    from irb_drake.io.cases import load_case
    from irb_drake.sim.simulation import case_model
    from irb_drake.viz.meshcat_robot import start_meshcat
    from irb_drake.viz.replay import animate_case, write_animation

    case = load_case(args.case)
    case_model(case)  # a bad [robot] table is one line before anything starts
    out = check_output_file("--out", args.out, suffixes=(".html", ".htm"))
    meshcat = start_meshcat(args.host, None)
    animation = animate_case(case, meshcat)
    del meshcat  # the page is static: the server stops with its last reference (and a cycle in the replay)
    gc.collect()
    write_animation(animation, out)
    print(
        f"wrote {out}: {case.name} replayed in Meshcat ({animation.result.summary.steps} steps); "
        f"open it in a browser (add #t=0.5 to the address to pause at 0.5 s)"
    )
    return 0


def cmd_compare(args) -> int:
    from irb_drake.io.machine import machine_description
    from irb_drake.studies.compare import comparison_markdown, plot_comparison, run_comparison

    out_dir = output_dir(args, Path("runs") / "compare")
    docs = docs_dir(args)
    if docs is not None:
        from irb_drake.schemes.kdl_wdls import import_pykdl

        try:
            import_pykdl()
        except ImportError as err:
            raise InputError("--docs", f"the KDL rows would become 'skipped': {err}") from None
    results = run_comparison()
    m = machine_description()
    writers = {
        f"figures/comparison_{title.lower().replace(' ', '')}.png": (lambda t, r: lambda p: plot_comparison(t, r, p))(
            title, runs
        )
        for title, runs in results.items()
    }
    writers["comparison.md"] = text_writer(comparison_markdown(results, f"{m['cpu']} ({m['cores']} cores)"))
    files = out_dir.write(writers)
    if docs is not None:
        files += write_into(docs, writers)
    print(written(files))
    return 0


def cmd_fit(args) -> int:
    from irb_drake.io.cases import BUILTIN_CASES
    from irb_drake.studies.reconstruction_fit import (
        FIGURE,
        adoptable,
        fit_markdown,
        plot_loss,
        search,
        sign_variants,
        today_of,
    )
    from irb_drake.studies.reproduce import reproduction_cases

    out_dir = output_dir(args, Path("runs") / "fit")
    docs = docs_dir(args)
    evaluations = search(reproduction_cases())
    t1, t2 = BUILTIN_CASES["traj1-dls"], BUILTIN_CASES["traj2-a"]
    variants = sign_variants(t1, t2)
    writers = {
        "reconstruction_fit.md": text_writer(fit_markdown(evaluations, variants, t1.ik.epsilon)),
        FIGURE: lambda path: plot_loss(evaluations, path),
    }
    files = out_dir.write(writers)
    if docs is not None:
        files += write_into(docs, writers)
    best, today = evaluations[0], today_of(evaluations)
    print(
        f"fit: {len(evaluations)} candidates; best: {best.candidate.label()}, loss {best.loss:g} "
        f"(today's table: {today.loss:g}); {sum(adoptable(e, today) for e in evaluations)} candidates adoptable"
    )
    print(written(files))
    return 0


def _teleop_arm(args):
    """The teleoperated arm and its start: the IRb 2000, a case file's arm, or ``--model FILE --frame NAME``."""
    import numpy as np

    from irb_drake.io.cases import load_case_file
    from irb_drake.io.validation import check_joint_positions
    from irb_drake.model.kinematics import IRB2000_KINEMATICS
    from irb_drake.model.plant_kinematics import PlantKinematics
    from irb_drake.sim.simulation import case_model
    from irb_drake.viz.teleop import DEFAULT_Q0

    if args.case is not None and args.model is not None:
        raise InputError("--case", "give --case or --model, not both")
    if (args.model is None) != (args.frame is None):
        raise InputError("--frame" if args.model is not None else "--model", "--model and --frame go together")
    if args.case is not None:
        case = load_case_file(Path(args.case))
        model, q0 = case_model(case), np.array(case.q0)
    elif args.model is not None:
        packages = {}
        for item in args.package or ():
            name, sep, folder = item.partition("=")
            if not (sep and name and folder):
                raise InputError("--package", f"must be NAME=FOLDER, got {quote(item)}")
            packages[name] = folder
        try:
            model = PlantKinematics.with_default_base(Path(args.model), args.frame, args.base, packages=packages)
        except InputError as err:  # the [robot] table's fields are these options here
            options = {"robot.end_effector_frame": "--frame", "robot.base_frame": "--base"}
            raise InputError(options.get(err.field, "--model"), err.message) from None
        q0 = np.clip(
            model.controlled_positions(model.default_positions), model.lower_limits_rad, model.upper_limits_rad
        )
    else:
        model, q0 = IRB2000_KINEMATICS, DEFAULT_Q0
    if args.q0 is not None:
        q0 = check_joint_positions("--q0", args.q0, model)
    return model, q0


def cmd_teleop(args) -> int:
    from irb_drake.viz.teleop import run_teleop

    params = ik_parameters(args)
    model, q0 = _teleop_arm(args)
    duration = None
    if args.duration is not None:
        duration = check_number("--duration", args.duration, minimum=0.0, exclusive_minimum=True, unit="s")
    port = check_integer("--port", args.port, minimum=1, maximum=65535)
    run_teleop(params, q0, duration_s=duration, host=args.host, port=port, model=model)
    return 0
