"""The executors of :mod:`twolink_ve.evolve`: where a generation's genomes are learned."""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from twolink_ve import trainers
from twolink_ve._core import InvalidParameterError, TwoLinkError

INSTALL_HINT = (
    "--executor ray needs Ray, an optional extra of the package: "
    "pip install 'twolink-ve[ray]' (or pip install 'ray>=2.40'); "
    "--executor local (the default) needs nothing more"
)

KILL_HOOK = "TWOLINK_VE_TEST_KILL_BATCH"
"""Test hook, read by the driver: ``G:B`` or ``G:B:N`` makes the first N attempts (default 1)
of batch B (from 1) of generation G kill their own worker process while they compute."""

LOOPBACK = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
"""Ray reads it once, at import: "0" makes a Ray instance it starts bind and advertise only
the loopback address (Ray's single-machine mode)."""


class RayMissingError(ImportError):
    """``--executor ray`` without Ray installed."""


class RayUnreachableError(TwoLinkError):
    """``--address`` names a cluster that cannot be reached: the run does not start."""


CONNECT_TIMEOUT = 10.0
"""Seconds to wait for the head of a Ray cluster named by ``--address`` to answer."""


def check_reachable(
    address: str, timeout: float = CONNECT_TIMEOUT, given_as: str = "--address "
) -> None:
    """Raises :class:`RayUnreachableError`, naming ``address`` after ``given_as`` (the flag or
    ``RAY_ADDRESS=``), when it is blank or ``HOST:PORT`` (``ray://`` or not) opens no
    connection within ``timeout`` s, where Ray retries for minutes; other forms are Ray's."""
    import socket

    if not address.strip():
        raise RayUnreachableError(
            f"invalid {given_as.strip(' =')} {address!r}: expected auto, HOST:PORT or "
            "ray://HOST:PORT"
        )
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        return
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as e:
        reason = "no answer" if isinstance(e, TimeoutError) else (e.strerror or str(e))
        raise RayUnreachableError(
            f"cannot reach the Ray cluster at {given_as}{address}: {reason} "
            f"(waited up to {timeout:g} s); check the address, or start the cluster with "
            "`ray start --head`"
        ) from None


# Ray's exceptions of a task whose worker or node died (those this Ray version has).
_LOST = ("WorkerCrashedError", "NodeDiedError", "LocalRayletDiedError", "ObjectLostError")


class BatchLostError(TwoLinkError):
    """A batch lost its worker more often than the retries allow; the run stops, and its
    checkpoint still holds the last generation done."""


@dataclass(frozen=True)
class Retry:
    """A batch sent again because its worker died."""

    generation: int
    batch: int
    batches: int
    genomes: int
    attempt: int
    reason: str

    def _lost(self) -> str:
        return (
            f"generation {self.generation}: batch {self.batch} of {self.batches} "
            f"({self.genomes} genomes) lost its worker"
        )

    def __str__(self) -> str:
        return f"{self._lost()} ({self.reason}); sent again (retry {self.attempt})"


def split(genomes: np.ndarray, batches: int) -> list[np.ndarray]:
    """Deals the genomes into at most ``batches`` non-empty batches, round robin. ask()
    lists the learners (the long runs) first, so each batch gets a like share of them."""
    n = max(1, min(batches, len(genomes)))
    return [genomes[i::n] for i in range(n)]


class LocalExecutor:
    """Every genome of a generation in this process, on ``threads`` threads (0: every core),
    with the GIL released — the same work as the native binary's step."""

    name = "local"

    def __init__(self, threads: int = 0) -> None:
        if isinstance(threads, bool) or not isinstance(threads, int) or not 0 <= threads <= 1024:
            raise InvalidParameterError(
                f"invalid threads {threads!r}: expected a whole number from 0 to 1024 "
                "(0: one per core)"
            )
        self.threads = threads
        self.retries: list[Retry] = []

    def describe(self) -> str:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
        return f"{self.threads or cores or os.cpu_count() or 1} threads"

    def evaluate(self, genomes: np.ndarray, settings: str, generation: int) -> list[dict]:
        return [trainers.evaluate_genomes(genomes, settings, threads=self.threads)]

    def close(self) -> None:
        pass


def _kill_self() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def _evaluate_task(genomes: np.ndarray, settings: str, threads: int, die: bool) -> dict:
    """A Ray task; with ``die`` (``KILL_HOOK``) its worker kills itself mid-batch."""
    if die:
        timer = threading.Timer(0.05, _kill_self)
        timer.daemon = True
        timer.start()
        trainers.evaluate_genomes(genomes, settings, threads=threads)
        _kill_self()
    return trainers.evaluate_genomes(genomes, settings, threads=threads)


@contextlib.contextmanager
def sigint(handler: Any) -> Iterator[None]:
    """While active, SIGINT goes to ``handler`` (a function, or ``signal.SIG_DFL``); the
    previous handler is restored on exit. Outside the main thread Python's handler stays."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, handler) if main else None
    try:
        yield
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


def _kill_plan() -> tuple[int, int, int] | None:
    text = os.environ.get(KILL_HOOK)
    if not text:
        return None
    try:
        parts = [int(x) for x in text.split(":")]
    except ValueError:
        parts = []
    if len(parts) not in (2, 3):
        raise InvalidParameterError(f"invalid {KILL_HOOK}={text!r}: expected G:B or G:B:N")
    g, b, n = [*parts, 1][:3]
    return g, b, n


def import_ray(start_local: bool) -> Any:
    """Ray, or :class:`RayMissingError` saying how to install it. An instance the run starts
    is kept on the loopback address and sends no usage statistics (set before Ray's import)."""
    if start_local and "ray" not in sys.modules:
        os.environ.setdefault(LOOPBACK, "0")
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
    except ImportError as e:
        raise RayMissingError(f"{INSTALL_HINT} ({e})") from None
    return ray


class RayExecutor:
    """The genomes of a generation in Ray tasks: dealt into ``batches`` batches (default:
    as many as tasks of ``task_cpus`` CPUs fit on the cluster at once), each task learning
    its batch with the native evaluator on ``task_cpus`` threads (default: the CPUs of the
    smallest node). A task whose worker or node dies is sent again, up to ``max_retries``
    times; each retry is logged and kept in :attr:`retries`.

    With no ``address`` (and no ``RAY_ADDRESS``), a Ray instance private to this run is
    started on this machine, on the loopback address, and stopped at the end. An
    ``address`` (``auto``, ``HOST:PORT``, ``ray://...``) joins a running cluster. When Ray
    is already initialised in this process, that session is used as it is.
    """

    name = "ray"

    def __init__(
        self,
        *,
        address: str | None = None,
        task_cpus: int | None = None,
        batches: int | None = None,
        max_retries: int = 3,
        log: Callable[[str], None] | None = None,
    ) -> None:
        start_local = address is None and not os.environ.get("RAY_ADDRESS")
        if address is not None:
            check_reachable(address)
        elif not start_local:
            check_reachable(os.environ["RAY_ADDRESS"], given_as="RAY_ADDRESS=")
        ray = import_ray(start_local)
        self._ray = ray
        self._log = log or (lambda _msg: None)
        self._kill = _kill_plan()
        self._owned = not ray.is_initialized()  # a Ray session of this run's own
        if self._owned:
            ray.init(
                address="local" if start_local else address,
                include_dashboard=False if start_local else None,
                logging_level=logging.WARNING,
            )
        cpus = sorted(
            int(n["Resources"].get("CPU", 0))
            for n in ray.nodes()
            if n.get("Alive") and n["Resources"].get("CPU", 0) >= 1
        )
        if not cpus:
            raise InvalidParameterError("the Ray cluster has no node with a CPU to run tasks on")
        self.nodes = len(cpus)
        self.task_cpus = task_cpus or cpus[0]
        if self.task_cpus > cpus[-1]:
            raise InvalidParameterError(
                f"invalid --task-cpus {self.task_cpus}: the largest node of the Ray cluster "
                f"has {cpus[-1]} CPUs"
            )
        self.batches = batches or max(1, sum(c // self.task_cpus for c in cpus))
        self.max_retries = max_retries
        self.retries: list[Retry] = []
        self._remote = ray.remote(_evaluate_task).options(
            num_cpus=self.task_cpus, max_retries=0, retry_exceptions=False
        )
        exc = ray.exceptions
        self._lost = tuple(getattr(exc, name) for name in _LOST if hasattr(exc, name))

    def describe(self) -> str:
        def n(count: int, what: str) -> str:
            return f"{count} {what}" + ("" if count == 1 else "s")

        return (
            f"Ray: up to {n(self.batches, 'task')} of {n(self.task_cpus, 'CPU')} per "
            f"generation on {n(self.nodes, 'node')}"
        )

    def _submit(self, batch: np.ndarray, settings: str, generation: int, index: int, attempt: int):
        die = False
        if self._kill is not None:
            g, b, n = self._kill
            die = generation == g and index + 1 == b and attempt < n
        return self._remote.remote(batch, settings, self.task_cpus, die)

    def evaluate(self, genomes: np.ndarray, settings: str, generation: int) -> list[dict]:
        ray = self._ray
        parts = split(genomes, self.batches)
        pending = {}
        for i, batch in enumerate(parts):
            pending[self._submit(batch, settings, generation, i, 0)] = (i, 0)
        results: list[dict | None] = [None] * len(parts)
        interrupted = threading.Event()  # Ctrl-C, acted on between Ray's calls
        try:
            with sigint(lambda *_: interrupted.set()):
                while pending:
                    # Short waits, so that Ctrl-C is acted on between Ray's calls, never
                    # inside one (an interrupted call can abort Ray's core).
                    done, _ = ray.wait(list(pending), num_returns=1, timeout=0.2)
                    if interrupted.is_set():
                        raise KeyboardInterrupt
                    if done:
                        self._collect(done[0], pending, parts, results, settings, generation)
            # Ctrl-C that came after the loop's last look (as the last answer was read), once
            # Python's own handler is back for any later one.
            if interrupted.is_set():
                raise KeyboardInterrupt
        finally:
            if pending:  # only after a failure or Ctrl-C: the generation is given up
                self._give_up(pending)
        return [r for r in results if r is not None]

    def _give_up(self, pending) -> None:
        """Stops the tasks of a generation given up. A Ray instance of this run's own is
        left to :meth:`close`, which stops its workers with it: cancelling a task just as
        it finishes races in Ray's core (2.61 aborts the driver with "Tried to complete
        task that was not pending"). On a cluster joined, the tasks are cancelled, so
        that they free their CPUs for the cluster's other jobs."""
        if self._owned:
            return
        for ref in pending:
            # Already finished or gone: nothing left to stop.
            with contextlib.suppress(Exception):
                self._ray.cancel(ref, force=True)

    def _collect(self, ref, pending, parts, results, settings, generation) -> None:
        """Takes the answer of one finished task, or sends it again if its worker died."""
        ray = self._ray
        i, attempt = pending.pop(ref)
        try:
            results[i] = ray.get(ref)
        except self._lost as e:
            attempt += 1
            retry = Retry(generation, i + 1, len(parts), len(parts[i]), attempt, type(e).__name__)
            if attempt > self.max_retries:
                raise BatchLostError(
                    f"{retry._lost()} {'once' if attempt == 1 else f'{attempt} times'} "
                    f"({retry.reason}), more than --max-retries {self.max_retries} allows"
                ) from None
            self.retries.append(retry)
            self._log(str(retry))
            again = self._submit(parts[i], settings, generation, i, attempt)
            pending[again] = (i, attempt)
        except ray.exceptions.RayTaskError as e:
            # An error of the batch itself (not of its worker): the same on any retry.
            cause = getattr(e, "cause", None)
            raise (cause if isinstance(cause, Exception) else e) from None

    def close(self) -> None:
        if self._owned and self._ray.is_initialized():
            self._ray.shutdown()
