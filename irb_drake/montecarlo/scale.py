"""``irb-drake study-scale``: the study's throughput in process and on local Dask workers, its ceilings, the
report's memory, and what they imply for a cluster.

* **Throughput.** The same study runs ``repeats`` times in each place, each into a temporary folder of its own
  and on a fresh cluster each time, so its cold start is measured too: the cluster's start, and the time until
  the first chunk starts on a worker.  The datasets must all be identical.  The median and the spread (least and
  most) of the repeats are reported.
* **Ceilings.** What bounds a cluster's rate beside the chunks themselves, measured here: the scheduler's round
  trip for a task that does nothing (a submission and its result), and the client's bookkeeping for one chunk
  (its record in ``chunks.jsonl``).  Each is a ceiling in runs/s: ``chunk_size`` runs per task.
* **The report's memory.** A dataset of ``report_runs`` runs, made by replicating the rows of the measured study
  (the runs' numbers changed, their values not), is reported on in a new process whose peak resident memory is
  measured.
* **The projection** assumes the nodes are machines like this one, each at the measured best local rate, adding
  up over nodes while below both ceilings; it states the cold start it adds.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from irb_drake.compiled import engine_threads
from irb_drake.io.report_template import render, table_rows
from irb_drake.montecarlo.cli_options import DEFAULT_CLUSTER_NODES
from irb_drake.montecarlo.dataset import DATASET_DIR, RUNS_DIR, chunk_path, read_results
from irb_drake.montecarlo.dataset_schema import FILE_SCHEMA
from irb_drake.montecarlo.execution import run_chunks
from irb_drake.montecarlo.ledger import record_chunk
from irb_drake.montecarlo.manifest import write_manifest
from irb_drake.montecarlo.study_spec import StudySpec

#: Studies whose duration on a cluster is projected [runs].
PROJECTED_RUNS = (10**6, 10**8)
#: The size of the replicated dataset whose report's memory is measured [runs].
REPORT_RUNS = 10**6
#: Runs per chunk of the replicated dataset (fewer, larger files; the report reads them all the same).
REPORT_CHUNK_SIZE = 20_000
#: The places whose rates are compared: one core, and two workers of one thread each.
ONE_CORE, TWO_WORKERS = "1 worker of 1 thread", "2 workers of 1 thread"
#: Tasks timed for the scheduler's round trip.
ROUND_TRIP_TASKS = 200


def _noop(i: int) -> int:
    return i


def scheduler_round_trip_s(tasks: int = ROUND_TRIP_TASKS) -> float:
    """Median per-task time of submitting a task that does nothing to a one-worker local cluster and getting its
    result, over ``tasks`` tasks in flight together [s]."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0"
    )
    with cluster, Client(cluster, set_as_default=False) as client:
        client.submit(_noop, -1, key="warm-up").result()
        start = time.perf_counter()
        futures = [client.submit(_noop, i, key=f"noop-{i}") for i in range(tasks)]
        client.gather(futures)
        return (time.perf_counter() - start) / tasks


def bookkeeping_s(chunks: int = 2000) -> float:
    """The client's time to record one chunk's files (``chunks.jsonl``) [s], over ``chunks`` records."""
    files = [
        {"path": f"results.parquet/scheme=dls/000000/chunk-{i:06d}.parquet", "rows": 250, "sha256": "0" * 64}
        for i in range(7)
    ]
    with tempfile.TemporaryDirectory(prefix="irb-drake-bookkeeping-") as tmp:
        start = time.perf_counter()
        for chunk in range(chunks):
            record_chunk(Path(tmp), chunk, files)
        return (time.perf_counter() - start) / chunks


def replicate_dataset(source: Path, spec: StudySpec, out: Path, runs: int) -> StudySpec:
    """A study folder at ``out`` whose dataset holds ``runs`` runs: the rows of ``source``'s study (of ``spec``)
    repeated, with new run and chunk numbers.  Returns its spec."""
    big = StudySpec(
        spec.seed,
        runs,
        REPORT_CHUNK_SIZE,
        spec.parameters,
        spec.batch_schemes,
        spec.diagram_schemes,
        spec.diagram_every,
    )
    write_manifest(out, big)
    rows = read_results(source, spec)
    for chunk in range(big.chunks):
        count = big.chunk_runs(chunk)
        for scheme, expected in big.chunk_files(chunk).items():
            part = rows.filter(pc.equal(rows["scheme"].cast(pa.string()), scheme))
            reps = -(-expected // part.num_rows)
            table = pa.concat_tables([part] * reps).slice(0, expected)
            first = chunk * big.chunk_size
            runs_of = pa.array(range(first, first + count), pa.int64())
            if expected != count:  # the Diagram subsample: its runs, in order
                runs_of = pa.array([r for r in range(first, first + count) if big.through_diagram(r)], pa.int64())
            table = table.set_column(table.schema.get_field_index("run"), "run", runs_of)
            table = table.set_column(
                table.schema.get_field_index("chunk"), "chunk", pa.array([chunk] * expected, pa.int32())
            )
            path = chunk_path(out, chunk, scheme)
            path.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(table.select(FILE_SCHEMA.names).cast(FILE_SCHEMA), path)
    return big


_REPORT_IN_A_NEW_PROCESS = """
import json, resource, sys
from pathlib import Path
from irb_drake.montecarlo.manifest import read_manifest
from irb_drake.montecarlo.report import study_writers
out, target = Path(sys.argv[1]), Path(sys.argv[2])
spec = read_manifest(out)
target.mkdir(parents=True, exist_ok=True)
(target / "figures").mkdir(exist_ok=True)
for name, write in study_writers(out, spec, [], "irb-drake study-scale").items():
    write(target / name)
print(json.dumps({"peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))
"""


def report_peak_memory(out: Path) -> dict:
    """The report of the study at ``out``, made in a new process: its peak resident memory and wall time."""
    with tempfile.TemporaryDirectory(prefix="irb-drake-report-") as tmp:
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", _REPORT_IN_A_NEW_PROCESS, str(out), tmp],
            capture_output=True,
            text=True,
            check=True,
            timeout=3600,
        )
        wall = time.perf_counter() - start
    return {**json.loads(done.stdout.strip().splitlines()[-1]), "wall_s": wall}


def places() -> dict[str, tuple[int | None, int | None]]:
    """Where the study runs, by name: ``(workers, threads per worker)`` of a local cluster (None: in process).
    One worker of one thread is one core, the unit that two workers of one thread each are measured against."""
    cores = engine_threads()
    found: dict[str, tuple[int | None, int | None]] = {"in process": (None, None), ONE_CORE: (1, 1)}
    if cores > 1:
        found[f"1 worker of {cores} threads"] = (1, cores)
    found[TWO_WORKERS] = (2, 1)
    return found


def measure_scale(
    spec: StudySpec, *, cluster_nodes: int = DEFAULT_CLUSTER_NODES, repeats: int = 3, report_runs: int = REPORT_RUNS
) -> dict:
    """Run ``spec`` ``repeats`` times in each of :func:`places`; their rates and cold starts, the ceilings, the
    report's memory on ``report_runs`` runs, and the projections."""
    with tempfile.TemporaryDirectory(prefix="irb-drake-scale-") as tmp:
        measured, identical = _measure_places(spec, repeats, Path(tmp))
        replicated = replicate_dataset(Path(tmp) / "in_process-0", spec, Path(tmp) / "replicated", report_runs)
        memory = report_peak_memory(Path(tmp) / "replicated")
        memory["runs"] = replicated.runs
        memory["rows"] = sum(replicated.chunk_rows(c) for c in range(replicated.chunks))
    round_trip = scheduler_round_trip_s()
    record = bookkeeping_s()
    ceilings = {
        "scheduler_round_trip_s": round_trip,
        "bookkeeping_s": record,
        "runs_per_s_by_scheduler": spec.chunk_size / round_trip,
        "runs_per_s_by_bookkeeping": spec.chunk_size / record,
    }
    best = max(measured, key=lambda name: measured[name]["runs_per_s"])
    return {
        "runs": spec.runs,
        "seed": spec.seed,
        "diagram_every": spec.diagram_every,
        "chunk_size": spec.chunk_size,
        "batch_schemes": len(spec.batch_schemes),
        "diagram_schemes": len(spec.diagram_schemes),
        "measured": measured,
        "identical_datasets": identical,
        "best_local": best,
        "cluster_nodes": cluster_nodes,
        "ceilings": ceilings,
        "report_memory": memory,
        **_projections(measured, best, ceilings, cluster_nodes),
    }


def _measure_places(spec: StudySpec, repeats: int, tmp: Path) -> tuple[dict, bool]:
    """Each place's medians and range over ``repeats`` runs of ``spec`` (a study folder each, in ``tmp``), and
    whether all the datasets are identical."""
    measured: dict = {}
    tables = []
    for name, (workers, threads) in places().items():
        trials = []
        for repeat in range(repeats):
            out = tmp / f"{name.replace(' ', '_')}-{repeat}"
            write_manifest(out, spec)
            trials.append(run_chunks(spec, out, workers=workers, worker_threads=threads, progress=False))
            tables.append(read_results(out, spec))
        rates = [t.runs_per_s for t in trials]
        first = tmp / f"{name.replace(' ', '_')}-0"
        size = sum(p.stat().st_size for folder in (DATASET_DIR, RUNS_DIR) for p in (first / folder).rglob("*.parquet"))
        measured[name] = {
            "runs": spec.runs,
            "repeats": repeats,
            "runs_per_s": statistics.median(rates),
            "runs_per_s_least": min(rates),
            "runs_per_s_most": max(rates),
            "startup_s": statistics.median(t.startup_s for t in trials),
            "first_chunk_start_s": statistics.median(t.first_chunk_start_s for t in trials),
            "wall_s": statistics.median(t.wall_s for t in trials),
            "parquet_bytes_per_run": size / spec.runs,
        }
    return measured, all(t.equals(tables[0]) for t in tables)


def _projections(measured: dict, best: str, ceilings: dict, cluster_nodes: int) -> dict:
    """The cluster's rate (``cluster_nodes`` machines like this one, each at its ``best`` place, under the
    ceilings), its cold start, and the hours and gigabytes of each of :data:`PROJECTED_RUNS`."""
    node_rate = measured[best]["runs_per_s"]
    cluster_rate = min(
        node_rate * cluster_nodes, ceilings["runs_per_s_by_scheduler"], ceilings["runs_per_s_by_bookkeeping"]
    )
    cold_s = measured[TWO_WORKERS]["startup_s"] + measured[TWO_WORKERS]["first_chunk_start_s"]
    bytes_per_run = measured["in process"]["parquet_bytes_per_run"]
    projections = {
        str(runs): {
            "hours_on_this_machine": runs / node_rate / 3600,
            "hours_on_cluster": (runs / cluster_rate + cold_s) / 3600,
            "bound_by": "the nodes" if cluster_rate == node_rate * cluster_nodes else "a ceiling",
            "dataset_gb": runs * bytes_per_run / 1e9,
        }
        for runs in PROJECTED_RUNS
    }
    return {"cluster_rate": cluster_rate, "cold_start_s": cold_s, "projections": projections}


def scale_rows(r: dict) -> dict[str, list[tuple[str, ...]]]:
    """The tables of the throughput page, from :func:`measure_scale`'s record: a row per place the study ran
    (``places``), per ceiling (``ceilings``) and per projected size (``projections``)."""
    c = r["ceilings"]
    places = [
        (
            name,
            f"{x['runs']}",
            f"{x['startup_s']:.2f}",
            f"{x['first_chunk_start_s']:.2f}",
            f"{x['wall_s']:.1f}",
            f"{x['runs_per_s']:.1f}",
            f"{x['runs_per_s_least']:.1f}",
            f"{x['runs_per_s_most']:.1f}",
            f"{x['parquet_bytes_per_run']:.0f}",
        )
        for name, x in r["measured"].items()
    ]
    ceilings = [
        (
            f"the scheduler's round trip for a task that does nothing ({ROUND_TRIP_TASKS} in flight, one worker)",
            f"{c['scheduler_round_trip_s'] * 1e3:.2f} ms per task",
            f"{c['runs_per_s_by_scheduler']:.0f}",
        ),
        (
            "the client's record of one chunk's files (`chunks.jsonl`)",
            f"{c['bookkeeping_s'] * 1e6:.0f} us per chunk",
            f"{c['runs_per_s_by_bookkeeping']:.0f}",
        ),
    ]
    projections = [
        (
            f"{int(runs):.0e}",
            f"{p['hours_on_this_machine']:.1f}",
            f"{p['hours_on_cluster']:.2f}",
            p["bound_by"],
            f"{p['dataset_gb']:.2f}",
        )
        for runs, p in r["projections"].items()
    ]
    return {"places": places, "ceilings": ceilings, "projections": projections}


def scale_markdown(r: dict, machine: dict, command: str) -> str:
    """``docs/study_scale.md`` from :func:`measure_scale`'s record (the template
    ``irb_drake/io/templates/study_throughput.md``)."""
    m, two, one = r["report_memory"], r["measured"][TWO_WORKERS], r["measured"][ONE_CORE]
    tables = scale_rows(r)
    return render(
        "study_throughput.md",
        command=command,
        cpu=machine["cpu"],
        cores=machine["cores"],
        batch_schemes=r["batch_schemes"],
        diagram_every=r["diagram_every"],
        diagram_schemes=r["diagram_schemes"],
        chunk_size=r["chunk_size"],
        repeats=two["repeats"],
        place_rows=table_rows(tables["places"]),
        datasets=len(r["measured"]) * two["repeats"],
        identical="identical" if r["identical_datasets"] else "NOT identical",
        two_workers_over_one_core=f"{two['runs_per_s'] / one['runs_per_s']:.2f}x",
        ceiling_rows=table_rows(tables["ceilings"]),
        report_runs=f"{m['runs']:.0e}",
        report_rows=m["rows"],
        report_peak_gb=f"{m['peak_rss_bytes'] / 1e9:.2f}",
        report_wall_s=f"{m['wall_s']:.0f}",
        cluster_nodes=r["cluster_nodes"],
        best_local=r["best_local"],
        best_runs_per_s=f"{r['measured'][r['best_local']]['runs_per_s']:.1f}",
        cold_start_s=f"{r['cold_start_s']:.1f}",
        projection_rows=table_rows(tables["projections"]),
    )
