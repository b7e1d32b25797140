"""What made a study's files: this package's build, its libraries' versions, and when (UTC)."""

from __future__ import annotations

import datetime
import functools
from importlib.metadata import PackageNotFoundError, version

from irb_drake.build import build_identity

#: Libraries whose versions the provenance records.
LIBRARIES = ("numpy", "scipy", "pyarrow", "drake", "dask", "distributed", "duckdb", "cython")


def _library_version(name: str) -> str | None:
    try:
        return version(name)
    except PackageNotFoundError:
        return None


@functools.cache
def _libraries() -> tuple[tuple[str, str | None], ...]:
    return tuple((name, _library_version(name)) for name in LIBRARIES)


def provenance() -> dict:
    """What made a file, here and now: this package's build (version, commit when known, the digest of the sources
    that ran: :func:`irb_drake.build.build_identity`), its libraries' versions and the time."""
    build = build_identity()
    return {
        "package_version": build["version"],
        "commit": build["commit"],
        "sources_sha256": build["sources_sha256"],
        "libraries": dict(_libraries()),
        "created_utc": now_utc(),
    }


def now_utc() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
