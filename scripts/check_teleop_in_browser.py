"""Drive a live ``irb-drake teleop`` session from headless Chromium, as a person would.

Starts the teleop server, opens its page, moves the vy and vz sliders, reads
the live sigma6/lambda/w readouts, presses Stop and Quit, and saves a
screenshot.  Needs Chromium and Playwright (not project dependencies):

    pip install playwright && python scripts/check_teleop_in_browser.py docs/teleop.png
"""

from __future__ import annotations

import subprocess
import sys
import time

from playwright.sync_api import sync_playwright

SLIDERS = ("vx [m/s]", "vy [m/s]", "vz [m/s]", "wx [rad/s]", "wy [rad/s]", "wz [rad/s]")
READOUTS = ("sigma5 estimate", "sigma6 estimate", "lambda (damping)", "w (wrist weight)")


def main(png: str) -> None:
    server = subprocess.Popen(
        [sys.executable, "-m", "irb_drake.cli", "teleop", "--duration", "120"], stdout=subprocess.PIPE, text=True
    )
    url = server.stdout.readline().split("open ")[1].split()[0]
    print(f"teleop server at {url}")
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path="/usr/bin/chromium",
            args=[
                "--no-sandbox",
                "--use-gl=swiftshader",
                "--enable-unsafe-swiftshader",
                "--disable-background-networking",
            ],
        )
        page = browser.new_page(viewport={"width": 1300, "height": 850})
        page.goto(url)
        time.sleep(3)
        page.get_by_text("Open Controls").click()

        def box(name):
            return page.locator("li.cr.number", has_text=name).locator("input")

        def readouts():
            return {name: float(box(name).input_value()) for name in READOUTS}

        print("start:", readouts())
        for name, value in (("vy [m/s]", 0.12), ("vz [m/s]", -0.12)):  # Trajectory 1's direction
            box(name).fill(str(value))
            box(name).press("Enter")
        for _ in range(12):
            time.sleep(0.5)
            print("driving:", readouts())
        page.screenshot(path=png)
        page.get_by_text("Stop (all sliders to 0)").click()
        time.sleep(1.0)
        print("after Stop: sliders", [float(box(n).input_value()) for n in SLIDERS], readouts())
        page.get_by_text("Quit").click()
        browser.close()
    server.wait(timeout=10)
    print(f"wrote {png}; server exited with {server.returncode}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "teleop.png")
