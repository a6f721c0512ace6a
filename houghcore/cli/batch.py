"""One pipeline task per mesh over many meshes: in this process, in a pool of processes, or on
a dask.distributed cluster. Results come back in input order; a bad file becomes a one-line
error for that file and the batch goes on.

Notes
-----
Worker processes are started with ``spawn`` (numba's and OpenBLAS's threads do not survive a
``fork``). Each worker sets numba to ``cores // workers`` threads (1 when there are as many
workers as cores), so the pool does not oversubscribe the machine; one file or ``jobs=1``
runs in this process with all threads and no pool. A task returns only small picklable
values (a :class:`~houghcore.assess.metrics.TableRow`, a dict of paths and counts), never a vote
grid. A worker that dies (a crash, the out-of-memory killer) breaks the pool; the files it
took down with it are run again one per fresh process, so only the culprit is reported.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path
from typing import Any

#: Seconds to wait for a dask scheduler to answer before giving up.
SCHEDULER_TIMEOUT = 10


class SchedulerError(RuntimeError):
    """``--scheduler`` cannot be used: dask.distributed is missing or the scheduler is unreachable."""


@dataclass(frozen=True)
class Result:
    """The outcome of one task: its ``value``, or the one-line ``error`` that stopped it.

    ``file`` is the task's first argument (its input file).
    """

    file: str
    value: Any = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


# -- errors ----------------------------------------------------------------------------------
def error_message(exc: BaseException, path=None) -> str:
    """One line naming ``path`` and the problem, as the CLI prints user errors."""
    if isinstance(exc, MemoryError):
        exc = MemoryError("not enough memory for this grid (use a larger cube size)")
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    from houghcore.io.errors import printable

    path = os.fspath(path) if isinstance(path, os.PathLike) else path
    if path and isinstance(path, str) and path not in text and printable(path) not in text:
        text = f"{path}: {text}"
    return text


def _internal_error(what: str, path) -> str:
    return f"{path}: internal error: {' '.join(what.split())}"


def _guarded(fn: Callable, args: tuple) -> tuple[bool, Any]:
    """``(True, fn(*args))``, or ``(False, error line)``; runs in the worker.

    User errors are those the CLI reports: MeshError and GridTooLargeError (both
    ValueError), ValueError, OSError, MemoryError. Anything else is a bug, reported as an
    internal error of that file; it does not stop the batch either.
    """
    try:
        return True, fn(*args)
    except (ValueError, OSError, MemoryError) as exc:
        return False, error_message(exc, args[0] if args else None)
    except Exception as exc:  # noqa: BLE001 - a bug in one file must not stop the batch
        return False, _internal_error(f"{type(exc).__name__}: {exc}", args[0] if args else None)


# -- the tasks ---------------------------------------------------------------------------------
def parameters_from_dict(d: dict):
    """The :class:`~houghcore.parameters.Parameters` of ``Parameters.as_dict()`` (lists back
    to tuples, nested option dicts back to their dataclasses)."""
    from houghcore.parameters import Parameters

    kwargs = {}
    for f in fields(Parameters):
        if f.name not in d:
            continue
        v = d[f.name]
        default = f.default_factory() if callable(f.default_factory) else f.default
        if isinstance(v, dict) and is_dataclass(default) and not isinstance(default, type):
            v = type(default)(**v)
        elif isinstance(v, list):
            v = tuple(v)
        kwargs[f.name] = v
    return Parameters(**kwargs)


def run_table_task(path, params_dict: dict, error: bool = False):
    """Table I row of one mesh file: load, detect, simplify, count (no file written).

    With ``error``, the row also carries the model's and the decimation baseline's error
    (:func:`houghcore.assess.assessment.with_error`).

    Returns
    -------
    houghcore.assess.metrics.TableRow
    """
    from houghcore.detectors.engine import run
    from houghcore.io.load import load_mesh
    from houghcore.pipeline import simplify, table_row

    mesh = load_mesh(path)
    params = parameters_from_dict(params_dict)
    result = run(mesh, params)
    simp = simplify(mesh, result.primitives, rest=params.rest, budget=result.budget, rule=result.rule)
    row = table_row(mesh, simp)
    if error:
        from houghcore.assess.assessment import with_error

        row = with_error(mesh, simp, row)
    return row


def run_simplify_task(path, out, params_dict: dict, preview=None) -> dict:
    """Simplify one mesh file and write ``out`` (+ its sidecar, + ``preview`` if given).

    Returns
    -------
    dict
        JSON values only: ``input``, ``output``, ``sidecar``, ``preview``, ``bytes``,
        ``primitives`` (each without its face list) and ``table`` (``TableRow.as_dict()``).
    """
    from houghcore.detectors.engine import run
    from houghcore.io.export import write_simplified
    from houghcore.io.load import load_mesh
    from houghcore.pipeline import simplify, table_row

    params = parameters_from_dict(params_dict)
    mesh = load_mesh(path)
    result = run(mesh, params)
    simp = simplify(mesh, result.primitives, rest=params.rest, budget=result.budget, rule=result.rule)
    written = write_simplified(out, mesh, simp, parameters=params.as_dict(), preview=preview)
    return {
        "input": os.fspath(path),
        "output": written["obj"],
        "sidecar": written["sidecar"],
        "preview": written["preview"],
        "bytes": written["bytes"],
        "primitives": [p.as_dict(with_faces=False) for p in simp.primitives],
        "table": table_row(mesh, simp).as_dict(),
    }


def run_report_task(path, params_dict: dict, out_dir, stem: str):
    """One mesh of ``houghcore report``: its Table I row with error columns and its Markdown
    section, its figures written as ``out_dir/<stem>.<figure>.png``
    (:func:`houghcore.assess.report.report_mesh`)."""
    from houghcore.assess.report import report_mesh

    return report_mesh(path, out_dir, parameters_from_dict(params_dict), stem=stem)


def table_row_from_dict(d: dict):
    """The :class:`~houghcore.assess.metrics.TableRow` of ``TableRow.as_dict()``."""
    from houghcore.assess.metrics import Counts, TableRow

    err = d.get("error_percent") or {}
    return TableRow(
        d["model"],
        Counts(**d["before"]),
        Counts(**d["after"]),
        d["primitives"],
        **err,
        file_vertices=d.get("file_vertices"),
        file_bytes=d.get("file_bytes"),
    )


# -- output names ------------------------------------------------------------------------------
def plan_outputs(inputs: Sequence, out_dir, *, preview_ext: str | None = None) -> list[tuple[Path, Path | None]]:
    """``(OUT/<stem>.simplified.obj, OUT/<stem>.preview.<ext> or None)`` for each input.

    Inputs sharing a stem get ``<stem>_2``, ``<stem>_3``, ...: no output (OBJ, sidecar or
    preview) is another's or an input file. Names depend on the input order only.
    """
    from houghcore.io.sidecar import sidecar_path

    inputs = [Path(p) for p in inputs]
    resolved = {p.resolve() for p in inputs}
    existing = [p for p in inputs if p.exists()]
    taken: set[str] = set()
    plan = []
    for p in inputs:
        for n in range(1, 2 * len(inputs) + 2):  # each other input or output blocks one n at most
            stem = p.stem if n == 1 else f"{p.stem}_{n}"
            obj = Path(out_dir) / f"{stem}.simplified.obj"
            prev = Path(out_dir) / f"{stem}.preview.{preview_ext}" if preview_ext else None
            targets = [obj, sidecar_path(obj)] + ([prev] if prev else [])
            names = {t.name.casefold() for t in targets}
            if names & taken or any(_is_input(t, resolved, existing) for t in targets):
                continue
            taken |= names
            plan.append((obj, prev))
            break
        else:  # pragma: no cover - unreachable by the bound above
            raise ValueError(f"no free output name for {p} in {out_dir}")
    return plan


def _is_input(target: Path, resolved: set, existing: list) -> bool:
    if target.resolve() in resolved:
        return True
    if not target.exists():
        return False
    return any(os.path.samefile(target, p) for p in existing)  # hard links


# -- running -----------------------------------------------------------------------------------
#: Below this many input bytes in all, a batch runs in this process: a worker process costs
#: about 1 s to start (imports and numba's cache), more than small meshes take to process.
POOL_MIN_BYTES = 8 * 2**20


def auto_jobs(paths) -> int:
    """Worker processes for a batch when ``--jobs`` is not given: every core for big inputs,
    1 (this process, all threads) when the files are small enough that a pool would only
    add start-up time."""
    total = 0
    for p in paths:
        try:
            total += os.path.getsize(p)
        except OSError:
            pass  # reported when the task opens it
    return default_jobs() if total >= POOL_MIN_BYTES else 1


def default_jobs() -> int:
    """The CPUs this process may use (``os.cpu_count()`` where affinity is unknown)."""
    if hasattr(os, "process_cpu_count"):
        return os.process_cpu_count() or 1
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0)) or 1
    return os.cpu_count() or 1


def run_batch(
    fn: Callable, items: Sequence[tuple], *, jobs: int | None = None, scheduler=None, progress=None
) -> list[Result]:
    """Run ``fn(*args)`` for every ``args`` in ``items``; one :class:`Result` each, in input order.

    Parameters
    ----------
    fn : callable
        A module-level function (workers import it by name), e.g. :func:`run_table_task`.
    items : sequence of tuple
        The arguments of each task; the first is the task's file.
    jobs : int, optional
        Worker processes; default :func:`default_jobs`. With ``jobs=1`` or a single item the
        tasks run in this process, with all of numba's threads.
    scheduler : str or distributed.Client, optional
        Run the tasks on this dask.distributed scheduler instead (``jobs`` is then ignored).
    progress : callable, optional
        ``progress(done, total, file)`` after each finished task.

    Raises
    ------
    SchedulerError
        dask.distributed is not installed, or the scheduler cannot be reached.
    ValueError
        ``jobs`` is not a positive whole number.
    """
    items = [tuple(a) for a in items]
    if jobs is None:
        jobs = default_jobs()
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive whole number, got {jobs!r}")
    report = _Counter(len(items), progress)
    if scheduler is not None:
        outcomes = _run_dask(fn, items, scheduler, report)
    elif jobs == 1 or len(items) <= 1:
        outcomes = []
        for args in items:
            outcomes.append(_guarded(fn, args))
            report(args)
    else:
        outcomes = _run_pool(fn, items, min(jobs, len(items)), report)
    return [Result(_label(a), value=v) if ok else Result(_label(a), error=v) for a, (ok, v) in zip(items, outcomes)]


def _label(args: tuple) -> str:
    return os.fspath(args[0]) if args and isinstance(args[0], (str, os.PathLike)) else str(args[0] if args else "")


class _Counter:
    def __init__(self, total: int, progress):
        self.total, self.done, self.progress = total, 0, progress

    def __call__(self, args: tuple) -> None:
        self.done += 1
        if self.progress:
            self.progress(self.done, self.total, os.path.basename(_label(args)))


def _init_worker(numba_threads: int | None) -> None:
    """Pool worker start-up: Ctrl+C is the parent's to handle; numba gets its share of cores."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if numba_threads:
        import numba

        # numba.config sets its options from the environment at run time (globals()), unseen by mypy
        numba.set_num_threads(max(1, min(numba_threads, numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]


def _pool(workers: int, numba_threads: int | None):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_init_worker,
        initargs=(numba_threads,),
    )


def _stop(executor) -> None:
    """Cancel what has not started and end the workers now (on Ctrl+C)."""
    executor.shutdown(wait=False, cancel_futures=True)
    for proc in list((getattr(executor, "_processes", None) or {}).values()):
        if proc.is_alive():
            proc.terminate()


def _run_pool(fn, items, workers: int, report) -> list:
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    outcomes: list = [None] * len(items)
    broken = []
    ex = _pool(workers, max(1, default_jobs() // workers))
    try:
        futures = {ex.submit(_guarded, fn, args): i for i, args in enumerate(items)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                outcomes[i] = fut.result()
            except BrokenProcessPool:
                broken.append(i)
                continue
            except Exception as exc:  # noqa: BLE001 - e.g. arguments that cannot be pickled
                outcomes[i] = (False, _internal_error(f"{type(exc).__name__}: {exc}", _label(items[i])))
            report(items[i])
    except BaseException:
        _stop(ex)
        raise
    ex.shutdown(wait=True)
    if broken:
        _rerun_alone(fn, items, sorted(broken), workers, outcomes, report)
    return outcomes


def _rerun_alone(fn, items, indices, workers: int, outcomes: list, report) -> None:
    """Run each task a dead worker took down in a process of its own, ``workers`` at a time,
    so the one that kills its process is the only one reported."""
    from concurrent.futures import ThreadPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    def one(i):
        ex = _pool(1, max(1, default_jobs() // workers))
        try:
            return ex.submit(_guarded, fn, items[i]).result()
        except BrokenProcessPool:
            return False, _internal_error("the worker process died (a crash, or out of memory)", _label(items[i]))
        finally:
            ex.shutdown(wait=True)

    with ThreadPoolExecutor(max_workers=workers) as threads:
        for i, outcome in zip(indices, threads.map(one, indices)):
            outcomes[i] = outcome
            report(items[i])


def _run_dask(fn, items, scheduler, report) -> list:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SchedulerError("--scheduler needs dask.distributed: pip install 'hough-simplify[dask]'") from None
    own = not isinstance(scheduler, Client)
    if own:
        try:
            client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise SchedulerError(
                f"cannot reach the dask scheduler at {scheduler}: {' '.join(str(exc).split())}"
            ) from None
    else:
        client = scheduler
    try:
        futures = client.map(_dask_task, [fn] * len(items), items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures):
            report(items[index[fut.key]])
        outcomes = []
        for args, fut in zip(items, futures):
            try:
                outcomes.append(fut.result())
            except Exception as exc:  # noqa: BLE001 - a lost worker, a task that could not be unpickled
                outcomes.append((False, _internal_error(f"{type(exc).__name__}: {exc}", _label(args))))
        client.cancel(futures)
        return outcomes
    finally:
        if own:
            client.close()


def _dask_task(fn, args) -> tuple[bool, Any]:
    """:func:`_guarded` on a dask worker, numba limited to this worker's share of its cores."""
    try:
        from distributed import get_worker

        share = max(1, default_jobs() // max(1, get_worker().state.nthreads))
        import numba

        # numba.config sets its options from the environment at run time (globals()), unseen by mypy
        numba.set_num_threads(max(1, min(share, numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    except Exception:  # noqa: BLE001 - thread tuning is best effort, never a task failure
        pass
    return _guarded(fn, args)


__all__ = [
    "Result",
    "SchedulerError",
    "auto_jobs",
    "default_jobs",
    "error_message",
    "parameters_from_dict",
    "plan_outputs",
    "run_batch",
    "run_simplify_task",
    "run_table_task",
    "table_row_from_dict",
]
