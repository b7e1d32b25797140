"""The machine a measurement or a study ran on: its CPU, cores and the versions that matter for the numbers."""

from __future__ import annotations

import importlib
import os
import platform
from pathlib import Path

import numpy as np


def machine_description() -> dict:
    """CPU, cores and the versions that matter for these numbers."""
    from importlib.metadata import PackageNotFoundError, version

    import scipy

    from irb_drake.compiled import COMPILED_MODULES, engine_threads, is_compiled

    try:
        drake_version = version("drake")
    except PackageNotFoundError:
        drake_version = "unknown"

    info: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            info.setdefault(key.strip(), value.strip())  # the first core's
    except OSError:
        pass
    cpu = info.get("model name") or platform.processor() or platform.machine()
    mhz = float(info["cpu MHz"]) if "cpu MHz" in info else None
    return {
        "cpu": cpu,
        "cpu_mhz": mhz,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "engine": "compiled"
        if all(is_compiled(importlib.import_module(m)) for m in COMPILED_MODULES)
        else "uncompiled",
        "engine_threads": engine_threads(),
        "drake": drake_version,
        "os": f"{platform.system()} {platform.release()}",
    }
