"""Screenshot an HTML page (e.g. an ``irb-drake animate`` replay) with headless Chromium.

    python scripts/screenshot.py runs/traj1-dls.html docs/animation_traj1_dls.png --time 0.5

``--time`` pauses the replay at that moment (the page's ``#t=`` anchor).
Needs Chromium (Debian: ``apt-get install chromium``); WebGL runs on SwiftShader.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def screenshot(html: Path, png: Path, *, time_s: float | None, size: str = "1200,800") -> None:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if chromium is None:
        sys.exit("error: chromium: not found; install it (Debian: apt-get install chromium)")
    url = html.resolve().as_uri() + (f"#t={time_s}" if time_s is not None else "")
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                chromium,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--use-gl=swiftshader",
                "--enable-unsafe-swiftshader",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                f"--user-data-dir={profile}",
                f"--window-size={size}",
                "--virtual-time-budget=3000",
                f"--screenshot={png.resolve()}",
                url,
            ],
            check=True,
            capture_output=True,
            timeout=120,
        )
    print(f"wrote {png}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("html", type=Path)
    parser.add_argument("png", type=Path)
    parser.add_argument("--time", type=float, default=None, help="pause the replay at this time [s]")
    args = parser.parse_args()
    screenshot(args.html, args.png, time_s=args.time)


if __name__ == "__main__":
    main()
