"""What the whole-process benchmarks share: the shared inputs beside the repository, and one
fresh process timed by wall clock and by CPU (all its threads: the steadier figure on a
shared machine)."""

from __future__ import annotations

import resource
import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "models"


def shared_inputs(organic: list[str], organic_setting, cad_setting, only=None) -> list[tuple[Path, object]]:
    """``[(path, setting)]``: the ``organic`` meshes of :data:`SHARED` that exist with
    ``organic_setting``, then every STL part of ``SHARED/cad`` with ``cad_setting``; only the
    file names or stems in ``only``, when given."""
    out = [(SHARED / name, organic_setting) for name in organic if (SHARED / name).exists()]
    cad = sorted((SHARED / "cad").glob("*")) if (SHARED / "cad").is_dir() else []
    out += [(p, cad_setting) for p in cad if p.suffix.lower() == ".stl"]
    return [(p, s) for p, s in out if not only or p.name in only or p.stem in only]


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(cmd: list[str]) -> tuple[float, float, subprocess.CompletedProcess]:
    """Wall and CPU seconds of ``cmd`` as a fresh process in the repository, and its result."""
    t0, c0 = time.perf_counter(), _children_cpu()
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)
    return time.perf_counter() - t0, _children_cpu() - c0, done


def last_error(done: subprocess.CompletedProcess) -> str:
    """The last line a failed process wrote to stderr."""
    return done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "failed"
