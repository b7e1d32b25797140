"""The documentation site builds with every warning an error (``mkdocs build --strict``): its pages, and the API
reference of every public name from the docstrings."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import irb_drake

REPO = Path(__file__).resolve().parent.parent


def test_the_site_builds_strict_with_every_page_and_the_public_api(tmp_path):
    site = tmp_path / "site"
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    config = (REPO / "mkdocs.yml").read_text()
    pages = [line.split(": ")[-1] for line in config.splitlines() if line.strip().startswith("- ") and ".md" in line]
    assert len(pages) >= 10
    for page in pages:
        assert (site / page.replace(".md", ".html")).is_file(), page
    api = (site / "api.html").read_text()
    for name in irb_drake.__all__:
        if name not in ("__version__", "BUILTIN_CASES", "CONTROL_PERIOD_S"):
            assert f'id="irb_drake.{name}"' in api, name
