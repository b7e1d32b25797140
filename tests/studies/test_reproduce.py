"""The reproduction pipeline: report, figures, exports; and the committed docs stay what it produces."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.io import loadmat

from irb_drake.io.outputs import check_output_dir
from irb_drake.studies.reproduce import report_markdown, reproduce, reproduction_cases, run_all
from irb_drake.studies.results_page import FIGURES

DOCS = Path(__file__).resolve().parents[2] / "docs"


def test_reproduce_writes_report_figures_and_exports_for_shortened_cases(tmp_path):
    cases = [c.replace(duration=0.6, blend=0.1) for c in reproduction_cases()]
    lines = []
    out, docs = tmp_path / "out", tmp_path / "docs"
    reproduce(check_output_dir("--out", out), docs, cases=cases, progress=lines.append)
    assert [line.split(":")[0] for line in lines[: len(cases)]] == [f"[{i}/8] {c.name}" for i, c in enumerate(cases, 1)]
    assert "0.600 s simulated in" in lines[0]
    report = (out / "report.md").read_text()
    assert report == (docs / "results.md").read_text()
    assert "| T2 a) two estimates | crossings detected |" in report
    for name, _ in FIGURES:
        for folder in (out, docs):
            png = (folder / "figures" / name).read_bytes()
            assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
            assert f"(figures/{name})" in report
    for case in cases:
        folder = out / case.name
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["case"] == case.name
        with np.load(folder / "log.npz") as npz:
            logs = {k: npz[k] for k in npz.files}
        header = (folder / "log.csv").read_text().splitlines()[0].split(",")
        assert header[:3] == ["t", "q_1", "q_2"] and "damping" in header and "sigma_estimates_2" in header
        table = np.loadtxt(folder / "log.csv", delimiter=",", skiprows=1)
        np.testing.assert_array_equal(table[:, header.index("q_5")], logs["q"][:, 4])
        mat = loadmat(folder / "log.mat")
        np.testing.assert_array_equal(mat["q"], logs["q"])
        np.testing.assert_array_equal(mat["t"][:, 0], logs["t"])
        assert mat["case_name"][0] == case.name


def test_committed_docs_results_is_what_reproduce_produces():
    results = run_all(reproduction_cases(), progress=lambda line: None)
    assert report_markdown(results) == (DOCS / "results.md").read_text(), "run: irb-drake reproduce --docs docs"


def test_every_figure_of_the_results_page_has_a_plot_and_no_other():
    from irb_drake.studies.reproduce import _FIGURE_PLANS
    from irb_drake.studies.results_page import FIGURES

    assert list(_FIGURE_PLANS) == [name for name, _ in FIGURES]
