"""Background jobs: generator functions run off the GUI thread, one at a time, newest wins.

A job is a generator function (a plain function is wrapped). Each ``yield`` hands a partial
result to ``on_yield`` in the GUI thread and is also where a cancelled job stops. Jobs are
grouped by *kind* (:class:`JobKind`: load, analysis, table, ...): submitting a job of a kind makes the
earlier jobs of that kind stale (a generation counter), so their late results are dropped
and they are asked to quit at their next ``yield``.

Jobs run on a private one-thread pool, so the numba kernels and the caches never see two
jobs at once; a stale job still queued returns at once without computing. A job submitted
with a higher ``priority`` (the user's own request, :data:`USER`) starts before the queued
background work (Table I, the error map, trimming, prefetch), not behind it.

Measuring jobs that touch no engine state or cache (the error map, trimming: arrays in,
arrays out) may ask for ``lane="side"``: a second one-thread pool, so their stages of
seconds never hold up the user's job. It is used only when numba's threading layer is
thread-safe (``omp`` or ``tbb``; two threads launching ``workqueue`` kernels abort the
process); otherwise such jobs run in the one pool, as any other. With
``synchronous=True`` (tests, headless figure mode) a job runs to completion inside
:meth:`Runner.submit` and its callbacks are called before ``submit`` returns.

A job says what it is doing with :func:`report` (``report("accepting", 3, 8)``), from any
function it calls, in its own thread: the step and its counts join the job's label in
:attr:`Runner.activity` ("Accepting (cylinders): accepting 3 of 8") and :meth:`Runner.counts`.
"""

from __future__ import annotations

import inspect
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING

from qtpy.QtCore import QObject, QThreadPool, QTimer, Signal, Slot

if TYPE_CHECKING:
    from superqt.utils import WorkerBase

#: Jobs (their workers and thread pools) left running by :meth:`Runner.abandon`: kept alive
#: here so no Qt object they emit from is deleted under them; see :func:`abandoned_running`.
_ABANDONED: list = []


class JobKind(StrEnum):
    """The kinds of the viewer's jobs: a job of a kind makes the earlier ones of it stale.

    A ``str`` enum: a kind equals its name (``JobKind.ANALYSIS == "analysis"``), and the
    runner groups any string the same way (tests use their own)."""

    LOAD = "load"  #: reading and preparing a mesh
    LOD = "lod"  #: the level-of-detail copy of a large mesh
    ANALYSIS = "analysis"  #: the engine state the user asked for
    PREFETCH = "prefetch"  #: the other kinds' engine states, when idle
    TABLE = "table"  #: Table I of the accepted substitutions
    TRIM = "trim"  #: the accepted surfaces inside their loops
    ERROR = "error"  #: the error map


BACKGROUND = 0  #: priority of work nobody waits for
USER = 10  #: priority of what the user waits for (the candidates after an edit, a load)

_here = threading.local()  # .job, .runner: the job running in this thread (report)


def report(what: str, done: int | None = None, total: int | None = None) -> None:
    """Say what the job running in this thread is doing, with counts when known: shown
    beside the job's label while it runs. Outside a job (a direct call) it does nothing."""
    job, runner = getattr(_here, "job", None), getattr(_here, "runner", None)
    if job is not None and runner is not None:
        runner.stepped.emit((job, str(what), done, total))


def step_text(label: str, step) -> str:
    """``label`` with the job's last :func:`report`: "Trimming: primitive 2 of 5"."""
    if not step:
        return label
    what, done, total = step
    counts = f" {done} of {total}" if done is not None and total else (f" {done}" if done is not None else "")
    return f"{label}: {what}{counts}"


def abandoned_running() -> bool:
    """Whether a job left behind by :meth:`Runner.abandon` still computes (then the process
    should end with ``os._exit``: a thread pool's destructor would wait for it)."""
    return any(pool.activeThreadCount() > 0 for pool in _ABANDONED if isinstance(pool, QThreadPool))


def side_lane_safe() -> bool:
    """Whether a second worker thread may run numba's parallel kernels beside the first:
    numba's threading layer is ``omp`` or ``tbb`` (not ``workqueue``). Unknown until a
    parallel kernel has run: then False."""
    try:
        import numba

        return numba.threading_layer() in ("omp", "tbb")
    except (ImportError, ValueError):
        return False


def _as_generator(fn):
    if inspect.isgeneratorfunction(fn):
        return fn

    def gen(*args, **kwargs):
        return fn(*args, **kwargs)
        yield  # pragma: no cover  (makes this a generator function)

    gen.__name__ = getattr(fn, "__name__", "job")
    return gen


@dataclass
class Job:
    kind: str
    generation: int
    label: str
    on_yield: Callable | None = None
    on_done: Callable | None = None
    on_error: Callable | None = None
    on_finished: Callable | None = None  # after it left the running set (stale or not)
    started: float = field(default_factory=time.perf_counter)
    worker: WorkerBase | None = None  # set by Runner.submit while it runs off the GUI thread
    step: tuple = ()  # (what, done, total) of its last report()


@dataclass(frozen=True)
class _Failure:
    """A job's exception, carried out of the worker as its return value.

    superqt reads a ``RuntimeError`` (and its subclasses: ``NotImplementedError``,
    ``RecursionError``) leaving a generator as "the worker was deleted": it only warns and
    emits neither ``errored`` nor ``finished``, so the error would vanish and the job
    would look busy forever. Every exception therefore leaves the worker this way.
    """

    exc: BaseException


class _Relay(QObject):
    """Lives in the GUI thread; worker signals connect to its slots (queued delivery)."""

    def __init__(self, runner: Runner, job: Job) -> None:
        super().__init__()
        self.runner, self.job = runner, job

    @Slot(object)
    def yielded(self, value) -> None:
        self.runner._deliver(self.job, "yield", value)

    @Slot(object)
    def returned(self, value) -> None:
        if isinstance(value, _Failure):
            self.runner._deliver(self.job, "error", value.exc)
        else:
            self.runner._deliver(self.job, "done", value)

    @Slot(object)
    def errored(self, exc) -> None:
        self.runner._deliver(self.job, "error", exc)

    @Slot()
    def finished(self) -> None:
        self.runner._finish(self.job)


class Runner(QObject):
    """Runs jobs off the GUI thread (or synchronously) and drops stale results.

    Signals
    -------
    activity(str)
        The labels of the current (non-stale) running jobs joined by ", ", "" when idle.
    """

    activity = Signal(str)
    stepped = Signal(object)  # (job, what, done, total) from report(), in the job's thread

    def __init__(self, *, synchronous: bool = False, parent=None) -> None:
        super().__init__(parent)
        self.synchronous = bool(synchronous)
        self._generation: dict[str, int] = {}
        self._running: dict[int, Job] = {}  # id(job) -> job, current or stale
        self._relays: dict[int, _Relay] = {}
        self._pool = QThreadPool(self)
        self._pool.setMaxThreadCount(1)
        self._side = QThreadPool(self)  # lane="side" (see the module's docstring)
        self._side.setMaxThreadCount(1)
        self._last_activity = ""
        self._abandoned = False
        self._finished: list = []  # (worker, relay) of finished jobs, see _bury
        self.stepped.connect(self._on_step)  # queued from a worker thread: runs in the GUI's

    # -- public ---------------------------------------------------------------------------
    def submit(
        self,
        kind: str,
        fn,
        *args,
        label: str = "",
        on_yield=None,
        on_done=None,
        on_error=None,
        on_finished=None,
        priority: int = BACKGROUND,
        lane: str = "main",
        **kwargs,
    ) -> Job:
        """Start ``fn(*args, **kwargs)``; earlier jobs of ``kind`` become stale.

        Queued jobs start by ``priority`` (highest first), then in the order submitted.
        ``lane="side"``: a measuring job that touches no engine state (see the module's docstring).

        ``on_finished()`` is called once the job has left the running set, after its result
        or error was delivered (when :meth:`running` no longer counts it): the place to
        start the next job of a chain."""
        gen = self._generation.get(kind, 0) + 1
        self._generation[kind] = gen
        for old in list(self._running.values()):
            if old.kind == kind and old.worker is not None:
                old.worker.quit()
        job = Job(kind, gen, label or kind, on_yield, on_done, on_error, on_finished)
        genfn = _as_generator(fn)
        if self.synchronous:
            self._run_inline(job, genfn, args, kwargs)
            return job
        from superqt.utils import create_worker

        def guarded(*a, **k):
            if not self.is_current(job):  # queued behind a newer job: skip the work
                return None
            _here.job, _here.runner = job, self
            try:
                return (yield from genfn(*a, **k))
            except Exception as exc:  # noqa: BLE001 - delivered to on_error (see _Failure)
                return _Failure(exc)
            finally:
                _here.job = _here.runner = None

        worker = create_worker(guarded, *args, _start_thread=False, **kwargs)
        worker.setAutoDelete(False)  # released in the GUI thread: see _bury
        relay = _Relay(self, job)
        worker.yielded.connect(relay.yielded)
        worker.returned.connect(relay.returned)
        worker.errored.connect(relay.errored)
        worker.finished.connect(relay.finished)
        job.worker = worker
        self._running[id(job)] = job
        self._relays[id(job)] = relay
        self._emit_activity()
        pool = self._side if lane == "side" and side_lane_safe() else self._pool
        pool.start(worker, int(priority))
        return job

    def is_current(self, job: Job) -> bool:
        return self._generation.get(job.kind, 0) == job.generation

    def cancel(self, kind: str | None = None) -> list[str]:
        """Make the running jobs of ``kind`` (all kinds when None) stale; their kinds."""
        kinds = []
        for job in list(self._running.values()):
            if (kind is None or job.kind == kind) and self.is_current(job):
                self._generation[job.kind] = job.generation + 1
                if job.worker is not None:
                    job.worker.quit()
                kinds.append(job.kind)
        self._emit_activity()
        return kinds

    def running(self, kind: str) -> bool:
        """Whether a current (non-stale) job of ``kind`` has not finished yet."""
        return any(j.kind == kind and self.is_current(j) for j in self._running.values())

    def current_labels(self) -> list[str]:
        """What each current job is doing: its label and its last :func:`report`."""
        return [step_text(j.label, j.step) for j in self._running.values() if self.is_current(j)]

    def counts(self) -> tuple:
        """``(done, total)`` of the first current job that reported both, else ``()``."""
        for j in self._running.values():
            if self.is_current(j) and j.step and j.step[1] is not None and j.step[2]:
                return (int(j.step[1]), int(j.step[2]))
        return ()

    @Slot(object)
    def _on_step(self, value) -> None:
        job, what, done, total = value
        if id(job) in self._running and self.is_current(job) and not self._abandoned:
            job.step = (what, done, total)
            self._emit_activity()

    def elapsed(self) -> float:
        """Seconds the oldest current job has been running (0 when idle)."""
        now = time.perf_counter()
        return max((now - j.started for j in self._running.values() if self.is_current(j)), default=0.0)

    def wait(self, timeout_ms: int = 30000) -> bool:
        """Block until every job finished and its results were delivered (tests, shutdown)."""
        from qtpy.QtCore import QCoreApplication

        deadline = time.perf_counter() + timeout_ms / 1000
        while self._running:
            self._pool.waitForDone(10)
            self._side.waitForDone(10)
            QCoreApplication.processEvents()
            if time.perf_counter() > deadline:
                return False
        return True

    def shutdown(self, timeout_ms: int = 5000) -> None:
        self.cancel()
        self._pool.waitForDone(timeout_ms)
        self._side.waitForDone(timeout_ms)

    def abandon(self) -> None:
        """Stop at once, waiting for nothing (the window closes): every job is cancelled and
        cut off from its callbacks; one still computing (a vote cannot be interrupted
        between its yields) finishes unseen in a thread pool that no longer belongs to this
        runner, so deleting the runner does not wait for it either."""
        self.cancel()
        self._abandoned = True
        busy = [j for j in self._running.values() if j.worker is not None]
        for job in busy:
            relay = self._relays.get(id(job))
            for name in ("yielded", "returned", "errored", "finished"):
                try:
                    getattr(job.worker, name).disconnect(getattr(relay, name))
                except (RuntimeError, TypeError, AttributeError):
                    pass
            _ABANDONED.append((job.worker, relay))
        self._running.clear()
        self._relays.clear()
        for name in ("_pool", "_side"):
            pool = getattr(self, name)
            if busy or pool.activeThreadCount():
                pool.setParent(None)
                _ABANDONED.append(pool)
                fresh = QThreadPool()
                fresh.setMaxThreadCount(1)
                setattr(self, name, fresh)
        self._emit_activity()

    # -- delivery -------------------------------------------------------------------------
    def _run_inline(self, job: Job, genfn, args, kwargs) -> None:
        self._running[id(job)] = job
        self._emit_activity()
        outer = getattr(_here, "job", None), getattr(_here, "runner", None)
        _here.job, _here.runner = job, self
        try:
            it = genfn(*args, **kwargs)
            while True:
                try:
                    value = next(it)
                except StopIteration as stop:
                    self._deliver(job, "done", stop.value)
                    break
                self._deliver(job, "yield", value)
                if not self.is_current(job):
                    it.close()
                    break
        except Exception as exc:  # noqa: BLE001 - handed to the job's error callback
            self._deliver(job, "error", exc)
        finally:
            _here.job, _here.runner = outer
            self._finish(job)

    def _deliver(self, job: Job, what: str, value) -> None:
        """Hand a result to its callback in the GUI thread.

        A result callback that raises is the job's error too: inline, ``_run_inline``
        catches it; from a worker, the job is made stale (its later results are dropped)
        and ``on_error`` gets the exception instead of Qt printing it and moving on.
        """
        if self._abandoned or not self.is_current(job):
            return
        cb = {"yield": job.on_yield, "done": job.on_done, "error": job.on_error}[what]
        if cb is None:
            if what == "error":
                raise value
            return
        if what == "error" or self.synchronous:
            cb(value)
            return
        try:
            cb(value)
        except Exception as exc:
            self._generation[job.kind] = job.generation + 1
            if job.worker is not None:
                job.worker.quit()
            self._emit_activity()
            if job.on_error is None:
                raise
            job.on_error(exc)

    def _finish(self, job: Job) -> None:
        self._running.pop(id(job), None)
        relay = self._relays.pop(id(job), None)
        if job.worker is not None:
            self._finished.append((job.worker, relay))
            job.worker = None
            QTimer.singleShot(0, self._bury)
        self._emit_activity()
        if job.on_finished is not None and not self._abandoned:
            job.on_finished()

    def _bury(self) -> None:
        """Let go of finished jobs' workers and relays, in the GUI thread, once the pool
        is idle. Neither may be deleted elsewhere: the pool thread deleting a worker (and its
        signal object) after its last ``finished`` while the GUI thread deletes the relay
        inside that signal's slot crashes PySide (two connected QObjects destroyed at once
        in two threads). Nor in the slot itself: the relay would die under its own call."""
        if not self._finished:
            return
        if self._pool.activeThreadCount() + self._side.activeThreadCount() > 0:  # still returning from run()
            QTimer.singleShot(50, self._bury)
            return
        self._finished.clear()

    def _emit_activity(self) -> None:
        text = ", ".join(dict.fromkeys(self.current_labels()))
        if text != self._last_activity:
            self._last_activity = text
            self.activity.emit(text)
