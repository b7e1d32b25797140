"""The tutorial notebook runs as written: the UR5's drop-in beside Drake's integrator through its wrist
singularity, its plots, and the arm in Meshcat on loopback."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parent.parent / "docs" / "notebooks" / "drop_in_ur5.ipynb"


def test_the_tutorial_notebook_runs_and_shows_ours_beside_drakes():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    assert not any(cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code")  # committed clean
    NotebookClient(notebook, timeout=300, kernel_name="python3").execute()
    printed = "".join(
        output.get("text", "")
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
        if output.get("output_type") == "stream" and output.get("name") == "stdout"
    )
    largest = dict(re.findall(r"^(ours|Drake's QP): largest translation error ([0-9.]+) mm", printed, flags=re.M))
    assert set(largest) == {"ours", "Drake's QP"}
    assert float(largest["ours"]) < float(largest["Drake's QP"])
    figures = [o for cell in notebook.cells for o in cell.get("outputs", []) if "image/png" in o.get("data", {})]
    assert len(figures) == 1
    assert re.search(r"in Meshcat at http://127\.0\.0\.1:\d+$", printed, flags=re.M)
