"""The commands that measure: ``bench``, ``sweep``, ``soak``."""

from __future__ import annotations

from pathlib import Path

from irb_drake.cli.exit_codes import EXIT_FAILED
from irb_drake.cli.options import docs_dir, output_dir
from irb_drake.cli.terminal import written
from irb_drake.io.outputs import (
    check_output_file,
    text_writer,
    write_file,
    write_into,
)
from irb_drake.io.validation import check_integer


def cmd_bench(args) -> int:
    import json

    from irb_drake.bench.benchmarks import run_benchmarks
    from irb_drake.bench.report import bench_summary, benchmarks_markdown

    json_path = check_output_file("--json", args.json, suffixes=(".json",)) if args.json else None
    markdown_path = check_output_file("--markdown", args.markdown, suffixes=(".md",)) if args.markdown else None
    results = run_benchmarks(start_times=not (args.no_start_times or args.quick), quick=args.quick)
    files = []
    if json_path is not None:
        files.append(write_file(json_path, text_writer(json.dumps(results, indent=2) + "\n")))
    if markdown_path is not None:
        files.append(write_file(markdown_path, text_writer(benchmarks_markdown(results))))
    print("\n".join(bench_summary(results)))
    if files:
        print(written(files))
    return 0


def cmd_sweep(args) -> int:
    from irb_drake.studies.sweep import DEFAULT_GRID, parse_grid, run_sweep, sweep_writers

    grid = {name: parse_grid(getattr(args, name), name) for name in DEFAULT_GRID}
    grid = {name: DEFAULT_GRID[name] if values is None else values for name, values in grid.items()}
    out_dir = output_dir(args, Path("runs") / "sweep")
    docs = docs_dir(args)
    points, wall = run_sweep(grid=grid)
    title = f"Trajectory 1, weighted DLS: {len(points)} runs of the batch engine in {wall:.1f} s"
    writers = sweep_writers(points, title.split(":")[0] + f" ({len(points)} parameter sets)")
    files = out_dir.write(writers)
    if docs is not None:
        files += write_into(docs, {f"figures/{name}": write for name, write in writers.items()})
    best = min(points, key=lambda p: p.final_translation_error_m if p.peak_speed_fraction_of_limit < 0.999 else 1e9)
    print(
        f"{title}; most accurate without saturation: epsilon {best.epsilon:g}, lambda_max {best.lambda_max:g}, "
        f"w_min {best.w_min:g}: {best.final_translation_error_m:.4f} m at {best.peak_joint_speed_rad_s:.2f} rad/s"
    )
    print(written(files))
    return 0


def cmd_soak(args) -> int:
    from irb_drake.studies.soak import run_soak, soak_markdown, soak_passed

    cycles = check_integer("--cycles", args.cycles, minimum=1, maximum=10_000_000)
    seed = check_integer("--seed", args.seed, minimum=0, maximum=2**63 - 1)
    markdown = check_output_file("--markdown", args.markdown, suffixes=(".md",)) if args.markdown else None
    report = run_soak(cycles, seed=seed)
    failed = soak_passed(report.figures)
    for name, value in report.figures.items():
        print(f"  {name}: {value}")
    if markdown is not None:
        write_file(markdown, text_writer(soak_markdown(report, seed)))
        print(f"wrote {markdown}")
    print("soak passed" if not failed else "soak FAILED: " + "; ".join(failed))
    return 0 if not failed else EXIT_FAILED
