"""Which modules are compiled when the package is built, and the switch that runs them uncompiled.

The law, the kinematics and the IRb 2000's inverse kinematics, the servo models,
the desired path, the singular values, the batch engine and the study's searches
for its lines are written once, as Python files in Cython's pure-Python
mode: each ``.py`` holds the code, its ``.pxd`` beside it the C signatures.
``pip install`` (``setup.py``) joins them into two sources and compiles them with
Cython into two extension modules (:data:`ENGINE_MODULES`); each compiled module
is then a view of one of them that holds the names its own source defines.
Nothing compiles at run time.

``IRB_DRAKE_UNCOMPILED=1`` in the environment, before ``irb_drake`` is first
imported, runs the same ``.py`` files as plain Python instead (for a debugger,
for coverage, and for the tests that check the compiled code against its own
source), with the ``cython`` package's pure-Python shadow of its types (a
dependency), about a hundred times slower.
"""

from __future__ import annotations

import contextlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextvars import ContextVar
from pathlib import Path

#: The modules compiled at install, in dependency order.
COMPILED_MODULES = (
    "irb_drake.model.joint_limits",
    "irb_drake.control.linalg",
    "irb_drake.control.svd",
    "irb_drake.control.damping",
    "irb_drake.control.saturation",
    "irb_drake.control.weighting",
    "irb_drake.control.feedback",
    "irb_drake.control.estimator",
    "irb_drake.control.faults",
    "irb_drake.control.bounded_solve",
    "irb_drake.control.cycle",
    "irb_drake.control.servo",
    "irb_drake.model.kinematics",
    "irb_drake.model.inverse_kinematics",
    "irb_drake.model.serial_chain",
    "irb_drake.model.arm",
    "irb_drake.motion.blended_line",
    "irb_drake.analysis.singular_values",
    "irb_drake.loop.closed_loop",
    "irb_drake.loop.trajectory_measures",
    "irb_drake.montecarlo.singular_lines",
    "irb_drake.montecarlo.arm_lines",
    "irb_drake.bench.kernel_parts",
)

#: The compiled modules of the study's measurements and searches and of the bench's timing loops: the second
#: extension module, :data:`STUDY_ENGINE_MODULE`, which cimports the first and compiles beside it.
_STUDY_MODULES = (
    "irb_drake.analysis.singular_values",
    "irb_drake.loop.trajectory_measures",
    "irb_drake.montecarlo.singular_lines",
    "irb_drake.montecarlo.arm_lines",
    "irb_drake.bench.kernel_parts",
)
#: The extension module of the law and the closed loop that runs it ...
ENGINE_MODULE = "irb_drake._engine"
#: ... and that of the other compiled modules.
STUDY_ENGINE_MODULE = "irb_drake._study_engine"
#: The extension modules the compiled modules are built into, each from its members' sources joined in the order
#: of :data:`COMPILED_MODULES` (``setup.py``); each compiled module is a view of its extension module that shows
#: the names its own source defines (:func:`install_engine_finder`).
ENGINE_MODULES = {
    ENGINE_MODULE: tuple(name for name in COMPILED_MODULES if name not in _STUDY_MODULES),
    STUDY_ENGINE_MODULE: _STUDY_MODULES,
}


def engine_of(module: str) -> str:
    """The extension module a compiled module is built into."""
    return next(engine for engine, members in ENGINE_MODULES.items() if module in members)


#: The environment variable that selects the uncompiled sources.
UNCOMPILED_SWITCH = "IRB_DRAKE_UNCOMPILED"

_ROOT = Path(__file__).resolve().parent.parent
_CIMPORTS = "cython.cimports."


def uncompiled() -> bool:
    """Whether this process runs the compiled modules from their ``.py`` sources."""
    return os.environ.get(UNCOMPILED_SWITCH, "") == "1"


def is_compiled(module) -> bool:
    """Whether an imported module is the compiled extension (not its ``.py`` source)."""
    return not str(getattr(module, "__file__", "")).endswith(".py")


class _Alias(importlib.abc.Loader):
    """Loads ``cython.cimports.X`` as the module ``X`` itself (what a cimport means to uncompiled code)."""

    def __init__(self, target: str):
        self.target = target

    def create_module(self, spec):
        return importlib.import_module(self.target)

    def exec_module(self, module) -> None:
        pass


class _SourceFinder(importlib.abc.MetaPathFinder):
    """Finds the compiled modules' ``.py`` sources ahead of the engine."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname.startswith(_CIMPORTS + "irb_drake"):
            return importlib.machinery.ModuleSpec(fullname, _Alias(fullname[len(_CIMPORTS) :]))
        if fullname in COMPILED_MODULES:
            source = _ROOT.joinpath(*fullname.split(".")).with_suffix(".py")
            return importlib.util.spec_from_file_location(fullname, source)
        return None


def install_source_finder() -> None:
    """Import the compiled modules from their sources from now on (:data:`UNCOMPILED_SWITCH`)."""
    import cython  # noqa: F401  (the pure-Python shadow of Cython's types, which the sources read)

    shadow = sys.modules["cython.cimports"]  # Cython's stand-in package; Python's import reads its __spec__
    if "__spec__" not in vars(shadow):
        shadow.__spec__ = importlib.machinery.ModuleSpec("cython.cimports", None, is_package=True)
    if not any(isinstance(f, _SourceFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _SourceFinder())


class _EngineView(importlib.abc.Loader):
    """Loads a compiled module as a module of its own name whose attributes are the engine's objects that its
    source defines (recorded at build, :mod:`irb_drake._engine_build`)."""

    def create_module(self, spec):
        return None  # a plain module

    def exec_module(self, module) -> None:
        try:
            from irb_drake._engine_build import MODULE_DOCS, MODULE_NAMES
        except ImportError:
            MODULE_DOCS, MODULE_NAMES = {}, {}
        names = frozenset(MODULE_NAMES.get(module.__name__, ()))
        module.__doc__ = MODULE_DOCS.get(module.__name__)

        extension = engine_of(module.__name__)

        def engine_attribute(name: str):
            # while the engine runs its own imports, a module they import finds the names defined so far
            engine = sys.modules.get(extension)
            if name in names and engine is not None and hasattr(engine, name):
                return getattr(engine, name)
            raise AttributeError(f"module {module.__name__!r} has no attribute {name!r}")

        module.__getattr__ = engine_attribute
        if extension not in sys.modules and importlib.util.find_spec(extension) is None:
            raise ImportError(
                f"{module.__name__} is compiled at install and this checkout's engine is not built: run "
                f"`pip install -e .`, or run the sources with {UNCOMPILED_SWITCH}=1",
                name=module.__name__,
            )
        engine = importlib.import_module(extension)
        module.__file__ = engine.__file__
        for name in names:
            if hasattr(engine, name):  # a C-only name (a cdef function, a typed constant) is not an attribute
                setattr(module, name, getattr(engine, name))


class _EngineFinder(importlib.abc.MetaPathFinder):
    """Finds the compiled modules in the engine, ahead of their ``.py`` sources."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname in COMPILED_MODULES:
            return importlib.machinery.ModuleSpec(fullname, _EngineView(), origin=engine_of(fullname))
        return None


def install_engine_finder() -> None:
    """Import the compiled modules from the engine (the default, without :data:`UNCOMPILED_SWITCH`)."""
    if not any(isinstance(f, _EngineFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _EngineFinder())


#: The engine's threads in this thread's context, where :func:`engine_threads_here` set them.
_THREADS_HERE: ContextVar[int | None] = ContextVar("irb_drake_engine_threads", default=None)


def engine_threads() -> int:
    """How many threads the compiled parallel loops use: those :func:`engine_threads_here` set in this thread,
    else ``OMP_NUM_THREADS`` when set, else the CPUs this process may run on (its affinity, where the system tells
    it)."""
    here = _THREADS_HERE.get()
    if here is not None:
        return here
    value = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    if value.isdigit() and int(value) > 0:
        return int(value)
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@contextlib.contextmanager
def engine_threads_here(threads: int) -> Iterator[None]:
    """Within the block, the compiled loops called from this thread use ``threads`` threads (a thread that runs one
    of several chunks side by side uses one); other threads are not affected."""
    token = _THREADS_HERE.set(max(1, int(threads)))
    try:
        yield
    finally:
        _THREADS_HERE.reset(token)


def run_in_blocks(count: int, task: Callable[[int, int], None]) -> None:
    """``task(start, stop)`` for blocks of ``range(count)``, on :func:`engine_threads` threads.

    The tasks are compiled loops that release the GIL, so the threads run them side by side.  Each task
    passes its arrays to the compiled loop itself, which makes typed views of them of its own: threads
    that sliced one shared typed view would contend for its reference count (an atomic in every slice),
    and each would run no faster than one.
    """
    threads = min(engine_threads(), max(count, 1))
    size = max(1, -(-count // (4 * threads)))  # four blocks per thread: a slow one delays the end little
    blocks = [(start, min(start + size, count)) for start in range(0, count, size)]
    if threads == 1:
        for start, stop in blocks:
            task(start, stop)
        return
    with ThreadPoolExecutor(threads, thread_name_prefix="irb-drake-engine") as pool:
        futures = [pool.submit(task, start, stop) for start, stop in blocks]
        try:
            for future in futures:
                future.result()
        except BaseException:  # Ctrl-C or a failed block: the blocks not started are dropped
            for future in futures:
                future.cancel()
            raise


def sources_digest(module: str) -> str:
    """SHA-256 of a module's ``.py`` and ``.pxd`` as they are now (``setup.py`` records it at build, with this)."""
    import hashlib

    base = _ROOT.joinpath(*module.split("."))
    digest = hashlib.sha256()
    for suffix in (".py", ".pxd"):
        path = base.with_suffix(suffix)
        digest.update(path.read_bytes() if path.exists() else b"")
    return digest.hexdigest()


def built_digests() -> dict[str, str]:
    """The digests of the sources the installed engine was built from, by module (``setup.py`` records them); none
    where it was built before builds were recorded, or never built."""
    try:
        from irb_drake._engine_build import SOURCES_DIGESTS
    except ImportError:
        return {}
    return dict(SOURCES_DIGESTS)


def stale_modules() -> list[str]:
    """The modules whose sources changed since the engine was built (an edited checkout): the compiled ones,
    and ``layout`` (the build reads it), whose engine still runs the old code."""
    return [name for name, digest in built_digests().items() if digest != sources_digest(name)]


def warn_if_stale() -> None:
    """A ``RuntimeWarning`` when the compiled engine is older than its sources, naming the modules."""
    stale = stale_modules()
    if stale:
        import warnings

        names = ", ".join(name.removeprefix("irb_drake.") for name in stale)
        warnings.warn(
            f"the compiled engine is older than its sources ({names}): rebuild it with `pip install -e .`, "
            f"or run the sources with {UNCOMPILED_SWITCH}=1",
            RuntimeWarning,
            stacklevel=2,
        )
