"""The benchmark harness and the flop count of a cycle (their numbers, not their speed)."""

from __future__ import annotations

from pathlib import Path

from irb_drake.bench.benchmarks import bench_batch
from irb_drake.bench.cycle_cost import bench_cycle
from irb_drake.bench.report import benchmarks_markdown, diagram_rows, target_rows
from irb_drake.cli import main
from irb_drake.io.cases import BUILTIN_CASES
from irb_drake.io.machine import machine_description


def test_bench_measures_every_implementation_and_renders_the_report():
    cycle = bench_cycle(repeats=1)
    assert set(cycle) == {"ours", "closed_loop_step", "generic_cycle", "plant_kinematics", "drake_differential_ik"}
    for stats in cycle.values():
        assert stats["calls"] == 126 == stats["configurations"] and 0 < stats["median_us"] <= stats["p99_us"]
    batch = bench_batch(runs=20)
    assert batch["runs"] == 20 and batch["all_finite"]
    rt = {
        key: {
            "wall_s": 0.01,
            "realtime_factor": f,
            "realtime_factor_range": [f - 10, f + 10],
            "per_step_us": 80.0,
            "steps": 125,
            "repeats": 5,
        }
        for key, f in (("ours_full_logging", 150.0), ("ours_without_loggers", 300.0), ("drake_integrator", 100.0))
    }
    for key, calls in (("ours_full_logging", 13.0), ("ours_without_loggers", 8.0)):
        rt[key].update(loggers=1 if key == "ours_full_logging" else 0, python_callbacks_per_step=calls)
    rt["ours_full_logging"].update(logs_s=0.0025, realtime_factor_with_logs=120.0)
    crossing = {"update_us": 5.0, "output_port_us": 3.0, "periods": 2000}
    results = {
        "machine": machine_description(),
        "cycle": cycle,
        "realtime": rt,
        "batch": batch,
        "start": {"run_s": 1.6, "pydrake_import_s": 0.3, "over_pydrake_import_s": 1.3, "repeats": 3},
    }
    results["python_crossing"] = crossing
    targets = {target: rest for target, *rest in target_rows(results)}
    assert targets["full logging >= 3x Drake's integrator's real-time factor"] == ["1.500x", "not met"]
    start = (
        "`irb-drake run traj1-wdls --no-figure` in a new process, the first after an install as any later one: "
        "<= 0.8 s more than a bare `import pydrake.systems`"
    )
    assert targets[start] == ["1.60 s against 0.30 s: 1.30 s more", "not met"]
    assert ("ours, full logging", "10.0", "80", "150x (140x-160x)") in diagram_rows(results)
    text = benchmarks_markdown(results)  # every field of the template filled, the rows in it
    assert "$" not in text and all("| " + " | ".join(row) + " |" in text for row in target_rows(results))
    assert "on the 126 configurations of a Trajectory 1 run" in text
    # the counts the report renders are the built Diagram's: the Multiplexer's inputs, the signals after the run
    from irb_drake.io.log_signals import LOGGED_SIGNALS
    from irb_drake.sim.builders import build_case_diagram

    systems = {s.get_name(): s for s in build_case_diagram(BUILTIN_CASES["traj1-wdls"]).diagram.GetSystems()}
    stacked = systems["telemetry"].num_input_ports()
    after = len(LOGGED_SIGNALS) - 2  # singular_values and jacobian_singular_values, from the log
    assert (
        f"Full logging means `build_case_diagram`'s 1 `VectorLogSink` (one on the stacked telemetry of its {stacked} "
        f"systems), which holds {after} of the {len(LOGGED_SIGNALS)} logged signals; the other 2 "
        "(`singular_values`, `jacobian_singular_values`) are computed from the log after the run" in text
    )
    assert (
        "the 2 computed after the run included, took 2.5 ms more (median), which makes the real-time factor with "
        "full logging 120x (1.20x Drake's)" in text
    )
    assert "13.0 times per period with full logging, 8.0 times without loggers" in text


def test_bench_command_writes_its_json_and_markdown(tmp_path, capsys, monkeypatch):
    import json

    import irb_drake.model.urdf

    # an installed package has no checkout's models/: the bench builds its plants from the table's URDF text
    monkeypatch.setattr(irb_drake.model.urdf, "URDF_PATH", tmp_path / "no-checkout" / "irb2000.urdf")
    out = ["--json", str(tmp_path / "b.json"), "--markdown", str(tmp_path / "b.md")]
    assert main(["bench", "--quick", *out]) == 0
    results = json.loads((tmp_path / "b.json").read_text())
    assert {"machine", "cycle", "realtime", "batch"} <= set(results)
    assert (tmp_path / "b.md").read_text().startswith("# Benchmarks")
    printed = capsys.readouterr().out
    for name, s in results["realtime"].items():  # each figure with its range, as the JSON has them
        low, high = s["realtime_factor_range"]
        assert f"  {name}: {s['realtime_factor']:.0f}x [{low:.0f}-{high:.0f}]" in printed
    assert f"cycle: ours {results['cycle']['ours']['median_us']:.1f} us median (p99 " in printed
    assert f"load average at the start: {results['machine']['load_average'][0]:.2f} (1 min)" in printed
    # the layout the command-line guide documents
    readme = (Path(__file__).resolve().parents[2] / "docs" / "cli.md").read_text()
    documented = json.loads(readme.split("`irb-drake bench --json FILE` writes")[1].split("```json")[1].split("```")[0])
    assert set(documented) == set(results) | {"start"}
    for key in ("machine", "batch", "kernel_vs_peak"):
        assert set(documented[key]) == set(results[key])
    assert set(documented["flops"]) - {"..."} <= set(results["flops"])
    assert set(documented["cycle"]) == set(results["cycle"])
    assert set(documented["cycle"]["ours"]) == set(results["cycle"]["ours"])
    assert set(documented["realtime"]) == set(results["realtime"])
    assert set(documented["realtime"]["ours_full_logging"]) == set(results["realtime"]["ours_full_logging"])
    assert results["cycle"]["ours"]["median_us"] > 0 and results["realtime"]["drake_integrator"]["realtime_factor"] > 0


def test_the_flop_count_of_a_cycle_is_the_hand_count_of_its_algorithms():
    from irb_drake.bench.flop_count import count_cycle_flops

    n = rows = 6
    normal_equations = n * rows * 2 + (n * (n + 1) // 2) * rows * 2 + n  # J^T v, the upper half of J^T J, + lambda^2
    cholesky = sum(2 * j + 1 + (n - 1 - j) * (2 * j + 1) for j in range(n))  # each column: its diagonal, then the rest
    solve = 2 * n * n  # two triangular solves
    normalise = 2 * n + 1 + n + 2 + 1  # ||x||^2, sqrt, x / ||x||, 1 / ||x|| - lambda^2, sqrt
    counts = count_cycle_flops()
    assert counts["dls_solve"] == normal_equations + cholesky + solve
    assert counts["sigma6"] == solve + normalise
    assert counts["sigma5"] == solve + 2 * n + 2 * n + normalise  # and the deflation (v6 . z) v6
    assert counts["kinematics"] > 0 and counts["trig_calls"] == 12  # sine and cosine of six joint angles
    assert counts["total"] == sum(counts[p] for p in ("kinematics", "dls_solve", "sigma6", "sigma5", "other"))


def test_counted_as_the_paper_counts_the_solve_and_the_estimates_are_the_papers_numbers():
    """Section IV: 466 flops for the DLS solve, 92 for the sigma6 estimate, 115 for sigma5. Our count differs only
    by the additions that start each sum at zero (6 sums of J^T v and 21 of the upper half of J^T J; one sum in
    the sigma6 estimate's norm, two in sigma5's, the norm and the deflation's v6 . z) and by the square root each
    estimate takes of sigma_hat^2, which the paper keeps (eq. 12)."""
    from irb_drake.bench.flop_count import count_cycle_flops

    counts = count_cycle_flops()
    assert counts["accumulator_starts"]["dls_solve"] == 6 + 21
    assert (counts["accumulator_starts"]["sigma6"], counts["accumulator_starts"]["sigma5"]) == (1, 2)
    assert (counts["estimate_square_roots"]["sigma6"], counts["estimate_square_roots"]["sigma5"]) == (1, 1)
    paper = {"dls_solve": 466, "sigma6": 92, "sigma5": 115}
    assert {part: counts["as_the_paper_counts"][part] for part in paper} == paper
