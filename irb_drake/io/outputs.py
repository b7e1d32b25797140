"""Where the commands write: output places checked before any work, written all or nothing.

Every command checks its output places first (:func:`check_output_dir`,
:func:`check_output_file`, :func:`check_docs_dir`), so a bad path is one
error line before anything is simulated.  Then:

* a run's output directory is built whole in a staging directory beside it and
  renamed into place (:func:`write_tree`), replacing an old one whole, so its
  files never mix with an old run's;
* a single file is written beside its place and renamed into it
  (:func:`write_file`);
* refreshing committed documents writes each file beside its place first and
  then renames them all (:func:`write_into`), leaving the directory's other
  files as they are.

An interrupt (Ctrl-C, SIGTERM turned into an exception by the command line)
or a full disk while writing removes the staging files and any directory
that this call created, and leaves the old output as it was.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from irb_drake.errors import InputError, quote

#: Writes one file at the path it is given.
Writer = Callable[[Path], None]


def text_writer(text: str) -> Writer:
    """A writer of the given text (UTF-8)."""

    def write(path: Path) -> None:
        path.write_text(text, encoding="utf-8")

    return write


def _nearest_existing(path: Path) -> Path:
    path = Path(os.path.abspath(path))
    while not path.exists():
        path = path.parent
    return path


def _check_writable_parent(field: str, path: Path) -> None:
    """The nearest existing ancestor of ``path`` is a directory in which this process can create files."""
    ancestor = _nearest_existing(Path(path).parent)
    if not ancestor.is_dir():
        raise InputError(field, f"{quote(str(path))} is under {quote(str(ancestor))}, which is not a directory")
    try:  # a real probe: os.access says yes to root, even on a read-only file system
        os.rmdir(tempfile.mkdtemp(prefix=".irb-drake-probe-", dir=ancestor))
    except OSError as err:
        raise InputError(field, f"cannot write in {quote(str(ancestor))}: {err.strerror or err}") from None


def _is_precious(path: Path) -> bool:
    """Directories never replaced whole: the working directory, its ancestors, home, a repository."""
    resolved = path.resolve()
    cwd = Path.cwd().resolve()
    return resolved == cwd or resolved in cwd.parents or resolved == Path.home().resolve() or (path / ".git").exists()


def check_output_dir(field: str, path: Path | str, *, force: bool = False, owned: bool = False) -> Path:
    """An output directory that :func:`write_tree` can fill.

    ``path`` must be absent, an empty directory, or (with ``force``, or
    ``owned`` for a command's default place under ``runs/``) a directory to
    be replaced whole.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(field, f"{quote(str(path))} exists and is not a directory")
    if path.is_dir():
        if _is_precious(path):
            raise InputError(field, f"{quote(str(path))} is not a place for outputs (it would be replaced whole)")
        if not (force or owned) and any(path.iterdir()):
            raise InputError(field, f"{quote(str(path))} exists and is not empty; --force replaces it whole")
    _check_writable_parent(field, path)
    return path


def check_output_file(field: str, path: Path | str, *, suffixes: tuple[str, ...] = ()) -> Path:
    """An output file that :func:`write_file` can write (an existing file is replaced)."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise InputError(field, f"must end in {' or '.join(suffixes)}, got {quote(str(path))}")
    if path.is_dir():
        raise InputError(field, f"{quote(str(path))} is a directory, not a file")
    _check_writable_parent(field, path)
    return path


def check_docs_dir(field: str, path: Path | str) -> Path:
    """An existing documents directory whose files :func:`write_into` refreshes."""
    path = Path(path)
    if not path.is_dir():
        raise InputError(field, f"{quote(str(path))} is not an existing directory")
    _check_writable_parent(field, path / "x")
    return path


def _make_parents(directory: Path) -> list[Path]:
    """Create ``directory`` and its missing ancestors; return the ones created, outermost first."""
    missing = []
    d = Path(os.path.abspath(directory))
    while not d.exists():
        missing.append(d)
        d = d.parent
    created = []
    for d in reversed(missing):
        d.mkdir()
        created.append(d)
    return created


def _remove_created(created: list[Path]) -> None:
    for d in reversed(created):
        try:
            d.rmdir()
        except OSError:
            pass


def write_tree(out_dir: Path | str, writers: dict[str, Writer]) -> list[Path]:
    """Write the files ``writers`` names (paths relative to ``out_dir``) as one new ``out_dir``.

    The tree is built in a staging directory beside ``out_dir`` and renamed
    into place; an existing ``out_dir`` is replaced whole.  On any failure or
    interrupt the staging directory and the directories this call created are
    removed, and an old ``out_dir`` stays as it was.
    """
    out_dir = Path(out_dir)
    created = _make_parents(out_dir.parent)
    staging = old = None
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.staging-", dir=out_dir.parent))
        for relative, write in writers.items():
            target = staging / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            write(target)
        if out_dir.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old-", dir=out_dir.parent))
            os.replace(out_dir, old / "tree")
        os.replace(staging, out_dir)
        staging = None
    except BaseException:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        if old is not None and (old / "tree").exists() and not out_dir.exists():
            os.replace(old / "tree", out_dir)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        _remove_created(created)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return [out_dir / relative for relative in writers]


def _temporary_beside(path: Path) -> Path:
    # The temporary name keeps the suffix: writers such as matplotlib's savefig choose the format by it.
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(fd)
    return Path(name)


def write_into(directory: Path | str, writers: dict[str, Writer]) -> list[Path]:
    """Refresh files in an existing ``directory``: all are written beside their places, then renamed in.

    Other files of ``directory`` are left alone.  On failure no file is
    replaced and the temporary files are removed.
    """
    directory = Path(directory)
    targets = {relative: directory / relative for relative in writers}
    created: list[Path] = []
    temporaries: dict[str, Path] = {}
    try:
        for relative, write in writers.items():
            created += _make_parents(targets[relative].parent)
            temporaries[relative] = _temporary_beside(targets[relative])
            write(temporaries[relative])
        for relative, temporary in temporaries.items():
            os.replace(temporary, targets[relative])
    except BaseException:
        for temporary in temporaries.values():
            temporary.unlink(missing_ok=True)
        _remove_created(created)
        raise
    return list(targets.values())


def write_file(path: Path | str, writer: Writer) -> Path:
    """Write one file beside its place and rename it into place."""
    path = Path(path)
    return write_into(path.parent, {path.name: writer})[0]
