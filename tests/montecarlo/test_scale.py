"""The throughput page of ``irb-drake study-scale``: its tables from the measurement's record, every field filled."""

from __future__ import annotations

from irb_drake.montecarlo.scale import ONE_CORE, TWO_WORKERS, scale_markdown, scale_rows


def _place(k: int) -> dict:
    return {
        "repeats": 3,
        "runs": 1000 + k,
        "startup_s": 1.234 + k,
        "first_chunk_start_s": 0.5 + k,
        "wall_s": 12.3 + k,
        "runs_per_s": 81.2 + k,
        "runs_per_s_least": 80.1 + k,
        "runs_per_s_most": 82.9 + k,
        "parquet_bytes_per_run": 321.7 + k,
    }


RECORD = {
    "ceilings": {
        "scheduler_round_trip_s": 0.00123,
        "runs_per_s_by_scheduler": 12345.6,
        "bookkeeping_s": 0.000045,
        "runs_per_s_by_bookkeeping": 99999.1,
    },
    "report_memory": {"runs": 1e7, "rows": 123456, "peak_rss_bytes": 1.23e9, "wall_s": 45.6},
    "measured": {"in process": _place(0), TWO_WORKERS: _place(1), ONE_CORE: _place(2)},
    "batch_schemes": 5,
    "diagram_every": 100,
    "diagram_schemes": 2,
    "chunk_size": 50,
    "identical_datasets": False,
    "cluster_nodes": 8,
    "best_local": "in process",
    "cold_start_s": 3.21,
    "projections": {
        "1000000": {"hours_on_this_machine": 3.4, "hours_on_cluster": 0.45, "bound_by": "machines", "dataset_gb": 0.3},
    },
}


def test_the_tables_hold_each_place_ceiling_and_projection_of_the_record():
    tables = scale_rows(RECORD)
    assert [row[0] for row in tables["places"]] == ["in process", TWO_WORKERS, ONE_CORE]
    assert tables["places"][1][1:3] == ("1001", "2.23") and tables["places"][2][-1] == "324"
    assert tables["ceilings"][0][1:] == ("1.23 ms per task", "12346")
    assert tables["projections"] == [("1e+06", "3.4", "0.45", "machines", "0.30")]


def test_the_page_fills_every_field_and_says_when_the_datasets_differ():
    page = scale_markdown(RECORD, {"cpu": "a CPU", "cores": 2}, "irb-drake study-scale")
    assert "$" not in page and "NOT identical" in page
    assert "Two workers of one thread against one: 0.99x (medians)." in page
    for rows in scale_rows(RECORD).values():
        assert all("| " + " | ".join(row) + " |" in page for row in rows)
