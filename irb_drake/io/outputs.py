"""Where the commands write: output places checked before any work, written all or nothing, never the user's
(the rules are set out in ``docs/architecture.md``, "Where the commands write")."""

from __future__ import annotations

import ctypes
import errno
import os
import re
import secrets
import shutil
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from irb_drake import interrupts
from irb_drake.errors import InputError, quote
from irb_drake.io.output_marker import MARKER, NOT_OURS, marker_text, replaceable_reason

#: Writes one file at the path it is given.
Writer = Callable[[Path], None]


def _path(path: Path | str) -> str:
    """A path in an error message: escaped, and cut only when very long."""
    return quote(str(path), limit=200)


def text_writer(text: str) -> Writer:
    """A writer of the given text (UTF-8)."""

    def write(path: Path) -> None:
        path.write_text(text, encoding="utf-8")

    return write


_URL = re.compile(r"[A-Za-z][A-Za-z0-9+.-]+:/")


def check_not_url(field: str, path: Path | str) -> None:
    """A URL (``s3://...``, ``file:///...``) is refused: taken as a path it would be a local folder ``s3:``."""
    if _URL.match(str(path)):
        raise InputError(
            field,
            f"{_path(path)} is a URL: outputs go to folders (a mounted bucket or a shared file system: give its path)",
        )


def _resolved(field: str, path: Path | str) -> str:
    """``path`` with its links resolved; a link that loops is refused now, before any work."""
    try:
        return os.path.realpath(path, strict=True)
    except FileNotFoundError:
        return os.path.realpath(path)  # a new place, or a link to one: made there
    except OSError as err:
        raise InputError(field, f"{_path(path)}: {err.strerror or err}") from None


def _nearest_existing(path: Path) -> Path:
    path = Path(os.path.abspath(path))
    while not path.exists():
        path = path.parent
    return path


def _check_writable_parent(field: str, path: Path) -> None:
    """The nearest existing ancestor of ``path`` is a directory in which this process can create files."""
    ancestor = _nearest_existing(Path(path).parent)
    if not ancestor.is_dir():
        raise InputError(field, f"{_path(path)} is under {_path(ancestor)}, which is not a directory")
    try:  # a real probe: os.access says yes to root, even on a read-only file system
        os.rmdir(_new_dir(ancestor, ".irb-drake-probe-"))
    except OSError as err:
        raise InputError(field, f"cannot write in {_path(ancestor)}: {err.strerror or err}") from None


def _is_precious(path: Path) -> bool:
    """Directories never replaced, whatever they hold: the working directory, its ancestors, home."""
    resolved = path.resolve()
    cwd = Path.cwd().resolve()
    return resolved == cwd or resolved in cwd.parents or resolved == Path.home().resolve()


@dataclass(frozen=True)
class OutputDir:
    """A checked output directory: where it is, and whether a tool-written one there may be replaced."""

    path: Path
    """The place, absolute, with links and ``..`` resolved before any work."""
    replace: bool = False
    """``--force`` or a command's default place: an old output of this tool there is replaced."""
    command: str = ""
    """The command that writes it, recorded in the marker."""
    field: str = "--out"

    def write(self, writers: dict[str, Writer]) -> list[Path]:
        """:func:`write_tree` of ``writers`` at this place."""
        return write_tree(self.path, writers, replace=self.replace, command=self.command, field=self.field)


def check_output_dir(
    field: str, path: Path | str, *, force: bool = False, owned: bool = False, command: str = ""
) -> OutputDir:
    """An output directory that :func:`write_tree` can fill.

    ``path`` must be absent, an empty directory, or (with ``force``, or
    ``owned`` for a command's default place under ``runs/``) a directory this
    tool wrote (:func:`replaceable_reason`), to be replaced whole.
    """
    given = _path(path)
    check_not_url(field, path)
    path = Path(_resolved(field, path))
    if path.exists() and not path.is_dir():
        raise InputError(field, f"{given} exists and is not a directory")
    if path.is_dir():
        if os.path.ismount(path):
            raise InputError(
                field, f"{given} is a mount point, which an output cannot be renamed onto: give a folder inside it"
            )
        if _is_precious(path):
            raise InputError(field, f"{given} is not a place for outputs (it would be replaced whole)")
        reason = replaceable_reason(path)
        if reason is not None:
            raise InputError(field, f"{given} is not an irb-drake output ({reason}): {NOT_OURS}")
        if not (force or owned) and any(path.iterdir()):
            raise InputError(field, f"{given} exists and is not empty; --force replaces it whole")
    _check_writable_parent(field, path)
    return OutputDir(path, replace=force or owned, command=command, field=field)


def check_output_file(field: str, path: Path | str, *, suffixes: tuple[str, ...] = ()) -> Path:
    """An output file that :func:`write_file` can write (an existing file is replaced)."""
    check_not_url(field, path)
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise InputError(field, f"must end in {' or '.join(suffixes)}, got {_path(path)}")
    if path.is_dir():
        raise InputError(field, f"{_path(path)} is a directory, not a file")
    _check_writable_parent(field, path)
    return path


def check_docs_dir(field: str, path: Path | str) -> Path:
    """An existing documents directory whose files :func:`write_into` refreshes."""
    check_not_url(field, path)
    path = Path(path)
    if not path.is_dir():
        raise InputError(field, f"{_path(path)} is not an existing directory")
    _check_writable_parent(field, path / "x")
    return path


def _create_fresh(name_of: Callable[[str], Path], create: Callable[[Path], object]) -> Path:
    """The path ``name_of(token)`` for a fresh random token, created by ``create`` (which refuses an existing
    one with FileExistsError, so that nothing of anybody's is reused)."""
    while True:
        candidate = name_of(secrets.token_hex(4))
        try:
            create(candidate)
            return candidate
        except FileExistsError:
            continue


def _new_dir(parent: Path, prefix: str) -> Path:
    """A new directory of a fresh name in ``parent``, created with the umask's mode."""
    return _create_fresh(lambda token: Path(parent) / f"{prefix}{token}", Path.mkdir)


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


_RENAME_NOREPLACE = 1
_AT_FDCWD = -100


def _renameat2():
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        function = libc.renameat2
    except (OSError, AttributeError):  # pragma: no cover - not Linux with glibc 2.28 or later
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return function


_RENAMEAT2 = _renameat2()


def rename_noreplace(source: Path, target: Path) -> None:
    """Rename ``source`` to ``target`` in one step that fails (FileExistsError) if ``target`` exists."""
    if _RENAMEAT2 is not None:
        if _RENAMEAT2(_AT_FDCWD, os.fsencode(source), _AT_FDCWD, os.fsencode(target), _RENAME_NOREPLACE) == 0:
            return
        code = ctypes.get_errno()
        if code not in (errno.EINVAL, errno.ENOSYS):  # EINVAL, ENOSYS: not supported by this file system
            raise OSError(code, os.strerror(code), str(target))
    if os.path.lexists(target):  # pragma: no cover - the fallback, where renameat2 is not there
        raise FileExistsError(errno.EEXIST, os.strerror(errno.EEXIST), str(target))
    os.rename(source, target)  # pragma: no cover


def publish_tree(staging: Path, out_dir: Path, *, replace: bool, field: str = "--out") -> None:
    """Rename the finished ``staging`` directory to ``out_dir``, replacing only what the check allowed.

    ``out_dir`` may be absent or an empty directory; with ``replace``, also a
    directory of this tool's (:func:`replaceable_reason`).  Anything else found
    there now, such as a folder that appeared while the work went on, is left
    as it is, ``staging`` is removed and an :class:`InputError` says so.
    """
    aside = None
    replaced = False  # the old tree moved aside was checked as the tool's, and the new one took its place
    try:
        interrupts.check()  # a signal that a library swallowed: nothing is published after it
        if os.path.lexists(out_dir):
            aside = _new_dir(out_dir.parent, f".{out_dir.name}.old-")
            os.rename(out_dir, aside / "tree")
            old = aside / "tree"
            reason = "it is not a directory" if old.is_symlink() or not old.is_dir() else replaceable_reason(old)
            if reason is None and not replace and any(old.iterdir()):
                reason = "another run wrote it meanwhile, and --force was not given"
            if reason is not None:
                where = "it is left as it is" if _put_back(old, out_dir) else f"the old one is kept at {_path(old)}"
                raise InputError(
                    field,
                    f"{_path(out_dir)} changed while this command ran ({reason}): {where}, "
                    "and this command's output is not written",
                )
        try:
            rename_noreplace(staging, out_dir)
        except FileExistsError:
            kept = f" (the old output is kept at {_path(aside / 'tree')})" if aside is not None else ""
            raise InputError(
                field,
                f"{_path(out_dir)} appeared while this command wrote it: it is left as it is, "
                f"and this command's output is not written{kept}",
            ) from None
        replaced = True
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        # the old tree goes only once the new one replaced it; stopped short (an interrupt during the check), it
        # goes back to its place, or stays aside where that place was taken meanwhile
        if aside is not None and not replaced and os.path.lexists(aside / "tree"):
            _put_back(aside / "tree", out_dir)
        if aside is not None and (replaced or not os.path.lexists(aside / "tree")):
            shutil.rmtree(aside, ignore_errors=True)


def _put_back(old: Path, out_dir: Path) -> bool:
    """Rename the tree moved aside back to its place, unless that place was taken meanwhile: whether it went."""
    try:
        rename_noreplace(old, out_dir)
    except OSError:
        return False
    return True


def write_tree(
    out_dir: Path | str,
    writers: dict[str, Writer],
    *,
    replace: bool = False,
    command: str = "",
    field: str = "--out",
    contents: Iterable[str] | None = None,
) -> list[Path]:
    """Write the files ``writers`` names (paths relative to ``out_dir``), and its marker, as one new ``out_dir``.

    The marker lists ``contents`` (what the directory may come to hold, as patterns) or, by default, the files
    written.

    The tree is built in a staging directory beside ``out_dir`` and renamed
    into place by :func:`publish_tree` (an old tool output there is replaced
    whole with ``replace``).  On any failure or interrupt the staging
    directory and the directories this call created are removed, and an old
    ``out_dir`` stays as it was.
    """
    out_dir = Path(out_dir)
    created = _make_parents(out_dir.parent)
    staging = None
    try:
        staging = _new_dir(out_dir.parent, f".{out_dir.name}.staging-")
        marker = text_writer(marker_text(writers if contents is None else contents, command))
        for relative, write in {**writers, MARKER: marker}.items():
            target = staging / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            write(target)
        publish_tree(staging, out_dir, replace=replace, field=field)
    except BaseException:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        if not out_dir.exists():
            _remove_created(created)
        raise
    return [out_dir / relative for relative in writers]


def temporary_pattern(relative: str) -> str:
    """The names :func:`write_into` gives the temporary file of ``relative`` (a path or pattern), as a pattern."""
    path = Path(relative)
    return str(path.with_name(f".{path.stem}.*.tmp{path.suffix}"))


def _temporary_beside(path: Path) -> Path:
    # The temporary name keeps the suffix: writers such as matplotlib's savefig choose the format by it.
    def create(candidate: Path) -> None:
        os.close(os.open(candidate, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))  # the umask applies

    return _create_fresh(lambda token: path.parent / f".{path.stem}.{token}.tmp{path.suffix}", create)


def write_into(
    directory: Path | str, writers: dict[str, Writer], *, before_rename: Callable[[], None] | None = None
) -> list[Path]:
    """Refresh files in an existing ``directory``: all are written beside their places, then renamed in.

    Other files of ``directory`` are left alone.  ``before_rename``, called when all are written, may refuse
    (raise).  On failure no file is replaced and the temporary files are removed.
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
        interrupts.check()
        if before_rename is not None:
            before_rename()
        for relative, temporary in temporaries.items():
            os.replace(temporary, targets[relative])
    except BaseException:
        for temporary in temporaries.values():
            temporary.unlink(missing_ok=True)
        _remove_created(created)
        raise
    return list(targets.values())


def write_file(path: Path | str, writer: Writer, *, before_rename: Callable[[], None] | None = None) -> Path:
    """Write one file beside its place and rename it into place (``before_rename`` as for :func:`write_into`)."""
    path = Path(path)
    return write_into(path.parent, {path.name: writer}, before_rename=before_rename)[0]
