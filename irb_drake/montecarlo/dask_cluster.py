"""The Dask side of a study: the scheduler's address, a local cluster on loopback, the connection to a running
one, and the checks before the first chunk (every worker runs this build and sees the study folder)."""

from __future__ import annotations

import asyncio
import logging
import os
import re
import secrets
import signal
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from distributed.diagnostics.plugin import WorkerPlugin

from irb_drake.build import build_identity, describe
from irb_drake.errors import InputError, first_line, quote

_ADDRESS = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+):(\d{1,5})$")


def check_scheduler_address(text: str) -> str:
    """A Dask scheduler address ``tcp://HOST:PORT``, or an input error naming ``--scheduler``."""
    match = _ADDRESS.fullmatch(text) if isinstance(text, str) else None
    if match is None or not 1 <= int(match.group(2)) <= 65535:
        raise InputError("--scheduler", f"must be tcp://HOST:PORT with a port in 1..65535, got {quote(text)}")
    return text


class BuildMismatch(RuntimeError):
    """A worker runs another build of this package than the client (:func:`irb_drake.build.build_identity`)."""


def worker_build() -> dict:
    """This package's build where it runs (on a worker, the worker's)."""
    return build_identity()


def wait_for_workers(client, where: str, wait_s: float) -> None:
    """Wait until the scheduler has a worker, saying so, at most ``wait_s``; one line (``--wait-for-workers``)
    after that."""
    if client.scheduler_info().get("workers"):
        return
    print(f"study: waiting up to {wait_s:g} s for a worker to join {where}", file=sys.stderr, flush=True)
    try:
        client.wait_for_workers(1, timeout=wait_s)
    except TimeoutError:
        raise InputError(
            "--wait-for-workers",
            f"no worker joined {quote(where)} within {wait_s:g} s: start "
            "`dask worker` on the machines, or give a longer wait",
        ) from None


def check_workers(client, where: str) -> None:
    """One line naming a worker that cannot run this package, or runs another build of it, if there is one."""
    mine = build_identity()
    try:
        builds = client.run(worker_build)
    except Exception as err:  # the function could not be unpickled there: the package is missing
        raise InputError(
            "--scheduler",
            f"a worker at {quote(where)} cannot run irb-drake ({quote(first_line(err))}): "
            "install this package, the same build, on every worker",
        ) from None
    for address, theirs in sorted(builds.items()):
        if theirs != mine:
            raise InputError(
                "--scheduler",
                f"the worker {quote(address)} at {quote(where)} runs irb-drake {describe(theirs)}, "
                f"this client {describe(mine)}: install the same build everywhere",
            )


#: The names of the files by which the client and its workers prove that they see one study folder.
PROBE_PATTERN = ".irb-drake-probe-*"


def _probe_on_worker(folder: str, token: str) -> str:
    """On a worker: read the client's probe file in ``folder`` and write one of its own: its name, or ``!`` and
    what went wrong."""
    try:
        seen = (Path(folder) / f".irb-drake-probe-{token}").read_text()
        if seen != token:
            return "!the client's probe file holds something else there"
        mine = Path(folder) / f".irb-drake-probe-{token}-{secrets.token_hex(4)}"
        mine.write_text(f"{token} {os.getpid()}")
        return mine.name
    except OSError as err:
        return f"!{err.strerror or err}"


def check_shared_folder(client, where: str, out_dir: Path) -> None:
    """Before the first chunk: every worker reads a file the client wrote in the study folder and writes one the
    client then reads, so a worker that does not see the folder (another machine's disk, another mount) is one
    line now, not missing files at the end."""
    token = secrets.token_hex(8)
    probe = Path(out_dir) / f".irb-drake-probe-{token}"
    probe.write_text(token)
    try:
        answers = client.run(_probe_on_worker, str(Path(out_dir).resolve()), token)
        for address, answer in sorted(answers.items()):
            theirs = Path(out_dir) / answer if answer and not answer.startswith("!") else None
            if theirs is None or not theirs.is_file() or not theirs.read_text().startswith(token):
                why = answer[1:] if answer.startswith("!") else "what it wrote is not there"
                raise InputError(
                    "--out",
                    f"the worker {quote(address)} at {quote(where)} does not share the study "
                    f"folder {quote(str(out_dir))} ({quote(why)}): give --out a folder every worker "
                    "sees at the same path",
                )
    finally:
        for path in Path(out_dir).glob(f".irb-drake-probe-{token}*"):
            path.unlink(missing_ok=True)


_DASK_LOGGERS = ("distributed", "tornado", "bokeh")


def quiet_dask() -> None:
    """Dask's own log messages off in this process (:class:`QuietWorker` in the workers).

    Dask's logging config gives some children their own level (``distributed.client``: WARNING,
    ``tornado.application``: ERROR), so they do not follow their parent's: each configured logger under
    these names is set too.  Without that, a Ctrl-C that lands while the client waits on a result makes
    ``distributed.utils.sync``'s cancel callback log a traceback (a NameError in Dask's own code, whose
    future is not yet assigned) and the client warn that it reschedules a key.
    """
    names = set(_DASK_LOGGERS) | {
        name for name in logging.root.manager.loggerDict if name.split(".")[0] in _DASK_LOGGERS
    }
    for name in names:
        logging.getLogger(name).setLevel(logging.CRITICAL)


class QuietWorker(WorkerPlugin):
    """A worker plugin: Ctrl-C reaches a terminal's whole process group, but only the client handles it
    (and closes the cluster), and the workers' log messages stay off the terminal; workers that Dask
    restarts get the plugin again."""

    name = "irb-drake-quiet-worker"

    def setup(self, worker):
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        quiet_dask()


def start_local_cluster(workers: int, threads_per_worker: int):
    """A LocalCluster on 127.0.0.1 whose worker processes ignore SIGINT from the start: they inherit the ignored
    signal while they are spawned."""
    from distributed import LocalCluster

    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if in_main else None
    try:
        return LocalCluster(
            n_workers=workers,
            threads_per_worker=threads_per_worker,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
        )
    finally:
        if in_main:
            signal.signal(signal.SIGINT, previous)


class SchedulerLost(Exception):
    """The connection to the Dask scheduler broke while chunks were under way: finished chunks are kept."""


async def _identify(scheduler: str, timeout_s: float) -> dict:
    """The scheduler's answer to Dask's ``identity`` call, the whole exchange within ``timeout_s``."""
    from distributed.comm import connect

    async def exchange():
        comm = await connect(scheduler, timeout=timeout_s)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    return await asyncio.wait_for(exchange(), timeout_s)


def connect_scheduler(scheduler: str, timeout_s: float):
    """A client of the Dask scheduler at ``scheduler``.

    Dask's own ``Client(timeout=...)`` bounds the TCP connection but not the handshake after it, so a
    listener that is not a Dask scheduler (an HTTP server, a silent port) would hold it forever: the whole
    exchange is tried first, with the deadline on all of it.
    """
    from distributed import Client

    try:
        with ThreadPoolExecutor(1) as probe:  # a loop of its own, even where the caller's thread runs one
            identity = probe.submit(asyncio.run, _identify(scheduler, timeout_s)).result()
        if not isinstance(identity, dict) or identity.get("type") != "Scheduler":
            raise OSError(f"it answered, but not as a Dask scheduler: {str(identity)[:40]}")
        return Client(scheduler, timeout=f"{timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        reason = first_line(err)
        raise InputError(
            "--scheduler", f"no Dask scheduler answered at {quote(scheduler)} within {timeout_s:g} s ({quote(reason)})"
        ) from None
