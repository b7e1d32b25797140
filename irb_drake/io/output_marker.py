"""The marker of an output the tool wrote, ``.irb-drake``, and what may be replaced: a place that holds the marker
and nothing but what it lists (:func:`replaceable_reason`)."""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable
from fnmatch import fnmatchcase
from pathlib import Path

from irb_drake.build import package_version
from irb_drake.errors import quote

#: The file that marks a directory as written by this tool.
MARKER = ".irb-drake"


#: What a refusal of a folder that is not the tool's tells the user to do.
NOT_OURS = "remove it yourself or choose another --out"


def tool_version() -> str:
    """This package's installed version, as the markers record it (:func:`irb_drake.build.package_version`)."""
    return package_version()


def marker_text(contents: Iterable[str], command: str = "") -> str:
    """The marker of a directory that holds ``contents`` (paths relative to it, ``*`` patterns allowed)."""
    record = {"tool": "irb-drake", "version": tool_version(), "command": command, "contents": sorted(contents)}
    return json.dumps(record, indent=2) + "\n"


def marker_contents(directory: Path) -> list[str] | None:
    """The paths the marker of ``directory`` lists, or None where there is no valid marker."""
    marker = directory / MARKER
    if marker.is_symlink() or not marker.is_file():
        return None
    try:
        record = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("tool") != "irb-drake":
        return None
    contents = record.get("contents")
    if not isinstance(contents, list) or not all(isinstance(c, str) for c in contents):
        return None
    return contents


def _matches(relative: str, pattern: str) -> bool:
    parts, wanted = relative.split("/"), pattern.split("/")
    return len(parts) == len(wanted) and all(fnmatchcase(p, w) for p, w in zip(parts, wanted, strict=True))


def replaceable_reason(directory: Path) -> str | None:
    """Why ``directory`` may not be replaced by this tool, or None if it is empty or all of it is the tool's."""
    entries = list(directory.iterdir())
    if not entries:
        return None
    contents = marker_contents(directory)
    if contents is None:
        return f"no {MARKER} marker"
    folders = {"/".join(c.split("/")[:i]) for c in contents for i in range(1, c.count("/") + 1)}
    pending = [(directory, "")]
    while pending:
        folder, prefix = pending.pop()
        for entry in os.scandir(folder):
            relative = prefix + entry.name
            if entry.is_symlink():
                return f"it holds a link, {quote(relative)}"
            if entry.is_dir():
                if not any(_matches(relative, f) for f in folders):
                    return f"it holds {quote(relative + '/')}, which the tool did not write"
                pending.append((Path(entry.path), relative + "/"))
            elif not (relative == MARKER or (entry.is_file() and any(_matches(relative, c) for c in contents))):
                return f"it holds {quote(relative)}, which the tool did not write"
    return None


def remove_tool_output(directory: Path) -> bool:
    """Remove ``directory`` if all of it is this tool's (:func:`replaceable_reason`); return whether it was."""
    if not directory.is_dir() or directory.is_symlink() or replaceable_reason(directory) is not None:
        return False
    shutil.rmtree(directory)
    return True
