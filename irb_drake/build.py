"""What code this process runs: the package's version, its git commit and a digest of the sources it runs.

Every commit has the same version string, so the version alone cannot tell two builds apart: a worker that runs
a copy with another constant would write other rows under the same name.  :func:`build_identity` adds the
commit of the source tree (``+dirty`` with local changes, None outside a checkout) and the SHA-256 of the sources
that run here: for each module compiled at install, the sources the engine was built from (recorded
at build, :mod:`irb_drake._engine_build`), or its ``.py`` where it runs uncompiled; for every other module, its
``.py`` as it is now.  Two processes run the same code when their identities are equal.
"""

from __future__ import annotations

import functools
import hashlib
import subprocess
from pathlib import Path

from irb_drake.compiled import COMPILED_MODULES, built_digests, sources_digest, uncompiled

_PACKAGE = Path(__file__).resolve().parent


@functools.cache
def package_version() -> str:
    """This package's installed version ("unknown" in a source tree that is not installed), read once."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("irb-drake")
    except PackageNotFoundError:  # pragma: no cover - a source tree that is not installed
        return "unknown"


def source_commit() -> str | None:
    """The git commit of this package's source tree, where it is a checkout (``+dirty`` with local changes)."""
    root = _PACKAGE.parent
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("+dirty" if dirty else "")


def sources_sha256() -> str:
    """SHA-256 over the sources that run in this process (see the module's docstring), by module name."""
    built = {} if uncompiled() else built_digests()
    digest = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*.py")):
        if "__pycache__" in path.parts or path.name == "_engine_build.py":
            continue
        name = ".".join(("irb_drake", *path.relative_to(_PACKAGE).with_suffix("").parts))
        if name in COMPILED_MODULES and name in built:
            part = built[name]
        elif name in COMPILED_MODULES:
            part = sources_digest(name)  # the .py and its .pxd, as the build reads them
        else:
            part = hashlib.sha256(path.read_bytes()).hexdigest()
        digest.update(f"{name} {part}\n".encode())
    return digest.hexdigest()


@functools.cache
def build_identity() -> dict[str, str | bool | None]:
    """This process's build: ``version``, ``commit`` (or None), ``sources_sha256`` and ``compiled`` (whether the
    compiled modules run from the compiled engine)."""
    return {
        "version": package_version(),
        "commit": source_commit(),
        "sources_sha256": sources_sha256(),
        "compiled": not uncompiled(),
    }


def describe(identity: dict) -> str:
    """A build in a few words: version, commit and the start of the sources' digest."""
    commit = identity.get("commit") or "no commit"
    compiled = "" if identity.get("compiled", True) else ", uncompiled"
    return f"{identity.get('version')} ({commit}, sources {str(identity.get('sources_sha256'))[:12]}{compiled})"
