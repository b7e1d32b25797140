"""``scripts/any_robot.py``: it runs, writes its page and figure, and the committed page is its output's shape."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def table_labels(text: str) -> list[str]:
    """Headings and the first cell of every table row: what the page is made of, without its numbers."""
    return [
        line.split("|")[1].strip() if line.startswith("|") else line
        for line in text.splitlines()
        if line.startswith(("#", "| "))
    ]


def test_the_script_writes_the_page_the_repository_commits(tmp_path):
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "any_robot.py"), "--docs", str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    page = (tmp_path / "any_robot.md").read_text()
    for figure in ("any_robot.png", "any_robot_out_of_reach.png", "any_robot_epsilon.png"):
        assert (tmp_path / "figures" / figure).read_bytes().startswith(b"\x89PNG")
        assert f"(figures/{figure})" in page
    assert table_labels(page) == table_labels((ROOT / "docs" / "any_robot.md").read_text())
    for arm in ("UR5", "Panda"):
        section = page.split(f"## {arm}")[1].split("## ")[0]
        assert "Drake's integrator reports `stuck`:" in section
        rows = [line for line in section.splitlines() if line.startswith("| ours") or line.startswith("| Drake")]
        assert len(rows) == 4
        for row in rows:  # every measured cell is a number, the peak speed within the limit
            cells = [c.strip() for c in row.split("|")[2:-1]]
            assert all(re.fullmatch(r"[0-9.e+-]+", c) for c in cells), row
            assert float(cells[3]) <= 1.0 + 1e-9
