"""Run work units on a backend: in this process, a local process pool, or a Ray cluster.

:func:`run_units` hands each unit to the backend, streams the rows back as they finish (in
whatever order), retries a failed unit once, and reports the units that failed twice; it never
drops one silently. The backends run the same function on the same units, so they give the same
rows. A Ctrl-C (``KeyboardInterrupt``) stops handing out work; what finished has already been
given to ``on_row`` (the suite appends it to disk there).
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import threading
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field

from ttc_gym.benchmarks.suite.units import WorkUnit, run_unit

__all__ = [
    "Failure",
    "RunReport",
    "check_ray_address",
    "connect_ray",
    "connect_ray_or_exit",
    "default_workers",
    "interrupts_ignored",
    "run_units",
]


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


@dataclass(frozen=True)
class Failure:
    unit: WorkUnit
    attempts: int
    error: str
    """The last attempt's exception, one line."""


@dataclass
class RunReport:
    done: int = 0
    failures: list[Failure] = field(default_factory=list)
    retried: int = 0
    interrupted: bool = False


def _guarded(fn: Callable[[WorkUnit], dict], unit: WorkUnit) -> tuple[bool, object]:
    """Run ``fn(unit)`` and return (True, row) or (False, the exception as one line), so that an
    exception never has to cross a process boundary."""
    try:
        return True, fn(unit)
    except Exception as exc:
        first = (str(exc).strip().splitlines() or [""])[0]
        return False, f"{type(exc).__name__}: {first}" if first else type(exc).__name__


@contextlib.contextmanager
def interrupts_ignored():
    """Ignore Ctrl-C in this process while the block runs (the cleanup after the first one:
    more of them must not break it), then restore the handler that was there."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle


class _Serial:
    def __init__(self, fn):
        self.fn, self.queue = fn, deque()

    def submit(self, unit):
        self.queue.append(unit)

    def completed(self) -> Iterator[tuple[WorkUnit, bool, object, bool]]:
        unit = self.queue.popleft()
        yield (unit, *_guarded(self.fn, unit), True)

    def pending(self) -> int:
        return len(self.queue)

    def close(self, cancel: bool) -> None:
        self.queue.clear()


def _executor(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)


class _Pool:
    """A shared pool of ``workers`` processes. When a worker dies, every unit in flight fails
    with the pool and which one killed it is unknown: those units do not lose an attempt, and
    each is run again alone in a pool of one, where a death is its own."""

    def __init__(self, fn, workers: int):
        self.fn, self.workers = fn, workers
        self.pool = _executor(workers)
        self.futures: dict = {}  # future -> (unit, its executor, alone in it)
        self.suspects: set[WorkUnit] = set()

    def submit(self, unit):
        alone = unit in self.suspects
        ex = _executor(1) if alone else self.pool
        self.futures[ex.submit(_guarded, self.fn, unit)] = (unit, ex, alone)

    def completed(self):
        done, _ = wait(self.futures, return_when=FIRST_COMPLETED)
        out = []
        for fut in done:
            unit, ex, alone = self.futures.pop(fut)
            try:
                out.append((unit, *fut.result(), True))
            except BrokenProcessPool as exc:  # a worker died (killed, out of memory, crash)
                out.append((unit, False, f"worker process died: {exc}", alone))
                self.suspects.add(unit)
                if ex is self.pool:  # the pool's other futures fail too and come back here
                    self.pool.shutdown(wait=False, cancel_futures=True)
                    self.pool = _executor(self.workers)
            if alone:
                ex.shutdown(wait=False)
        yield from out

    def pending(self) -> int:
        return len(self.futures)

    def close(self, cancel: bool) -> None:
        executors = {ex for _, ex, _ in self.futures.values()} | {self.pool}
        if not cancel:
            for ex in executors:
                ex.shutdown(wait=True)
            return
        # Interrupted: the workers ignore SIGINT and would finish the unit in hand, and the
        # interpreter's exit would wait for them. End them now, and wait until they are gone,
        # so that no process outlives the run (the caller ignores further Ctrl-Cs meanwhile).
        processes = [
            p for ex in executors for p in (getattr(ex, "_processes", None) or {}).values()
        ]
        # and each executor's management thread: shutdown(wait=False) forgets it, and one
        # still closing its wake-up pipe when the interpreter exits races the exit's own
        # wake-up of it (CPython 3.11's concurrent.futures.process._python_exit, unlocked):
        # a rare "OSError: [Errno 9] Bad file descriptor" traceback after a Ctrl-C
        threads = [getattr(ex, "_executor_manager_thread", None) for ex in executors]
        for ex in executors:
            ex.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            proc.terminate()
        for proc in processes:
            proc.join(timeout=10)
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=10)
        for ex in executors:
            ex.shutdown(wait=True)
        for thread in threads:
            if thread is not None:
                thread.join(timeout=10)


class _Ray:
    def __init__(self, fn):
        import ray

        self.ray, self.fn, self.refs = ray, fn, {}
        self.remote = ray.remote(num_cpus=1, max_retries=0)(_guarded)

    def submit(self, unit):
        self.refs[self.remote.remote(self.fn, unit)] = unit

    def completed(self):
        ready, _ = self.ray.wait(list(self.refs), num_returns=1)
        for ref in ready:
            unit = self.refs.pop(ref)
            try:
                yield (unit, *self.ray.get(ref), True)
            except Exception as exc:  # the task or its worker died
                yield unit, False, f"{type(exc).__name__}: {str(exc).splitlines()[0]}", True

    def pending(self) -> int:
        return len(self.refs)

    def close(self, cancel: bool) -> None:
        if cancel:
            for ref in self.refs:
                self.ray.cancel(ref, force=True)
        self.refs.clear()


def check_ray_address(address: str, timeout_s: float = 3.0) -> None:
    """Raise ``ConnectionError`` when ``host:port`` cannot be reached (before Ray tries, which
    waits and retries for a long time). ``auto`` and ``ray://`` addresses are left to Ray."""
    if address == "auto" or address.startswith("ray://"):
        return
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit():
        raise ValueError(f"--ray must be 'auto' or HOST:PORT, got {address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise ConnectionError(f"no Ray cluster answers at {address}: {exc}") from None


def connect_ray(address: str) -> None:
    """Connect this process to the Ray cluster at ``address`` (``ConnectionError`` if not)."""
    try:
        import ray
    except ImportError:
        raise ConnectionError("--ray needs Ray: pip install -e '.[ray]'") from None
    check_ray_address(address)
    if ray.is_initialized():
        return
    try:
        ray.init(address=address, log_to_driver=False, logging_level="ERROR")
    except Exception as exc:
        raise ConnectionError(f"cannot connect to Ray at {address}: {exc}") from None


def connect_ray_or_exit(address: str | None) -> bool:
    """For a command's ``--ray ADDRESS``: connect when an address is given, or end the run with
    a one-line error (exit 2); whether the run uses Ray."""
    if address is None:
        return False
    from ttc_gym.utils.cli import fail

    try:
        connect_ray(address)
    except (ConnectionError, ValueError) as exc:
        fail(f"--ray {address}: {exc}".splitlines()[0])
    return True


def run_units(
    units: Iterable[WorkUnit],
    on_row: Callable[[WorkUnit, dict], None],
    *,
    workers: int = 1,
    ray: bool = False,
    fn: Callable[[WorkUnit], dict] | None = None,
    on_failure: Callable[[Failure], None] | None = None,
    retries: int = 1,
) -> RunReport:
    """Run every unit, calling ``on_row(unit, row)`` in the calling process as each finishes.

    Args:
        units: the work.
        on_row: receives each finished unit's row.
        workers: processes of the local pool (1: run here, in this process); ignored with Ray,
            which schedules one CPU per unit.
        ray: send the units to the Ray cluster this process is connected to
            (:func:`connect_ray`).
        fn: the function that runs a unit (default :func:`~ttc_gym.benchmarks.suite.units.run_unit`;
            tests pass one that fails on purpose).
        on_failure: receives each unit that failed ``retries + 1`` times.
        retries: how often a failed unit is run again.
    """
    units = list(units)
    fn = run_unit if fn is None else fn
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    report = RunReport()
    if not units:
        return report
    if ray:
        backend = _Ray(fn)
    elif workers == 1:
        backend = _Serial(fn)
    else:
        backend = _Pool(fn, min(workers, len(units)))
    attempts = dict.fromkeys(units, 0)
    try:
        for unit in units:
            backend.submit(unit)
        while backend.pending():
            for unit, ok, result, counts in backend.completed():
                attempts[unit] += counts  # not when it failed with others, cause unknown
                if ok:
                    on_row(unit, result)
                    report.done += 1
                elif attempts[unit] <= retries:
                    report.retried += 1
                    backend.submit(unit)
                else:
                    failure = Failure(unit, attempts[unit], str(result))
                    report.failures.append(failure)
                    if on_failure is not None:
                        on_failure(failure)
    except KeyboardInterrupt:
        report.interrupted = True
        with interrupts_ignored():  # a second Ctrl-C must not break the cleanup
            backend.close(cancel=True)
        return report
    backend.close(cancel=False)
    return report
