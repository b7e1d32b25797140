"""The Markdown pages that commands generate, as templates shipped in the package (``irb_drake/io/templates/``):
the prose is in the template, and the numbers and verdicts come from the records the command computed."""

from __future__ import annotations

from importlib.resources import files
from string import Template


def render(name: str, **values: object) -> str:
    """The template ``name`` with each ``$field`` replaced by ``values[field]`` (a field without a value is an
    error, ``KeyError``)."""
    text = (files("irb_drake.io") / "templates" / name).read_text(encoding="utf-8")
    return Template(text).substitute({field: str(value) for field, value in values.items()})


def table_rows(rows) -> str:
    """The rows of a Markdown table (each a sequence of cells, written with ``str``), a line each."""
    return "\n".join("| " + " | ".join(str(cell) for cell in row) + " |" for row in rows)
