"""The generated pages' templates: every field filled or an error, and each committed page in its template's shape."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

import pytest

from irb_drake.io.report_template import render

REPO = Path(__file__).resolve().parents[2]


def _template(name: str) -> str:
    return (files("irb_drake.io") / "templates" / name).read_text(encoding="utf-8")


def test_a_field_without_a_value_is_an_error_naming_it():
    with pytest.raises(KeyError) as missing:
        render("study_throughput.md", cpu="a CPU")
    assert missing.value.args == ("command",)  # the page's first field


@pytest.mark.parametrize(
    ("template", "page"),
    [
        ("robustness.md", "docs/robustness.md"),
        ("study_throughput.md", "docs/study_scale.md"),
        ("results.md", "docs/results.md"),
        ("study.md", "docs/study.md"),
        ("benchmarks.md", "docs/benchmarks.md"),
        ("benchmarks_flops.md", "docs/benchmarks.md"),
    ],
)
def test_a_committed_page_holds_its_template_s_fixed_lines_in_order(template, page):
    """The page was generated from this template: its lines without a field are all in the page, in order (a
    changed template needs the page generated again)."""
    committed = iter((REPO / page).read_text(encoding="utf-8").splitlines())
    fixed = [line for line in _template(template).splitlines() if "$" not in line]
    assert all(any(line == other for other in committed) for line in fixed)
