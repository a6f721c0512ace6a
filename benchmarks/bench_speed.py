"""The whole run against the fastest peer (issue 19): ``houghcore simplify --kinds all`` and
CGAL's Efficient RANSAC, each a fresh process on the same file, side by side.

Run ``python benchmarks/bench_speed.py`` (``--repeat`` runs of each, the best kept, default 3;
``--only`` file names). The shared meshes run at the default budget, the CAD parts at
``--max-error 0.001``. Ours is the command line as a user runs it: start-up, the JIT cache,
reading, the detection and writing the file. CGAL's process (this script with ``--peer``)
reads the file with houghcore's reader (no numba, no scipy), builds its point set from the face
centroids and normals, and runs Efficient RANSAC with all five kinds and
``benchmarks/bench_cad.py``'s settings (epsilon the budget in mesh units, cluster epsilon ten
times that, normal threshold 0.9, probability 0.01, at least 20 points or a thousandth); its
time includes its own start-up. Printed per file: the faces, both wall times, their ratio,
and both CPU times (all threads: the steadier figure on a shared machine). Benchmarks print
figures; they are not tests.

``--startup`` (no CGAL needed) takes the fixed start-up apart instead, for ``simplify`` at the
defaults on ``sphere.obj`` and ``cow.obj`` and ``simplify --kinds all --max-error 0.001`` on
``cylinder.stl`` and ``angle_block.STL`` (or the ``--only`` files), beside ``stats`` on the
same file: the whole process (best wall and best CPU of ``--repeat``), its imports by package
(``-X importtime``, wall; the imports numba makes on its first kernel load, its registries and
scipy.linalg, are counted there too) and each numba kernel's first call (loaded from numba's
cache or compiled; the first carries numba's own initialisation), in a process of its own.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from collections import Counter
from pathlib import Path

from _shared import REPO, SHARED, last_error, shared_inputs, timed

ORGANIC = ["sphere.obj", "cow.obj", "spot.obj", "penguin.obj", "human_man.obj"]
DEFAULT_BUDGET = 0.005  # houghcore.parameters.DEFAULT_MAX_ERROR, without importing it here
CAD_BUDGET = 0.001


def peer(path: Path, budget: float) -> int:
    """CGAL's run on ``path``: the point set of the face centroids and normals, all five kinds
    (:func:`bench_cad.efficient_ransac`)."""
    import numpy as np
    from bench_cad import efficient_ransac

    from houghcore.io.load import load_mesh

    mesh = load_mesh(path)
    v, f = np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    length = np.linalg.norm(n, axis=1)
    ok = length > 0
    shapes, _, _ = efficient_ransac(((a + b + c) / 3)[ok], n[ok] / length[ok, None], budget * float(mesh.diagonal))
    print(len(shapes))
    return 0


STARTUP = [("sphere.obj", None), ("cow.obj", None), ("cylinder.stl", CAD_BUDGET), ("angle_block.STL", CAD_BUDGET)]


def probe(argv: list[str]) -> int:
    """One command line run in this process with every numba kernel's first call timed
    (:meth:`numba.core.dispatcher.Dispatcher.compile`, patched as numba is imported, so that
    numba is imported when the command imports it): one JSON object on stdout."""
    import importlib.abc
    import importlib.machinery
    import io
    import time

    w0, c0 = time.perf_counter(), time.process_time()
    loads, depth = [], [0]

    def patch(module) -> None:
        compile_ = module.Dispatcher.compile

        def timed_compile(self, sig):
            w, c = time.perf_counter(), time.process_time()
            depth[0] += 1
            try:
                return compile_(self, sig)
            finally:
                depth[0] -= 1
                if not depth[0]:  # a kernel's callees are loaded with it
                    name = f"{self.py_func.__module__}.{self.py_func.__qualname__}"
                    loads.append((name, time.perf_counter() - w, time.process_time() - c))

        module.Dispatcher.compile = timed_compile

    class Hook(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name != "numba.core.dispatcher":
                return None
            spec = importlib.machinery.PathFinder.find_spec(name, path)
            run = spec.loader.exec_module

            def exec_module(module):
                run(module)
                patch(module)

            spec.loader.exec_module = exec_module
            return spec

    sys.meta_path.insert(0, Hook())
    sys.path.insert(0, str(REPO))
    from houghcore.cli.main import main as cli

    code = cli(argv, out=io.StringIO())
    print(json.dumps({"code": code, "wall": time.perf_counter() - w0, "cpu": time.process_time() - c0, "loads": loads}))
    return 0


def _imports(stderr: str) -> Counter:
    """Seconds of wall clock spent importing, by top-level package (``-X importtime``'s own
    time of each module, so a package's figure leaves out what it imported of others)."""
    by: Counter = Counter()
    for m in re.finditer(r"^import time:\s+(\d+) \|\s+\d+ \| *(\S+)$", stderr, re.M):
        by[m[2].split(".")[0]] += int(m[1]) / 1e6
    return by


def startup(repeat: int, only) -> None:
    """``--startup``: the table of start-up phases (module notes), then each run's slowest kernel loads."""
    from houghcore.io.load import load_mesh

    files = [(SHARED / n if n.endswith(".obj") else SHARED / "cad" / n, b) for n, b in STARTUP]
    files = [(p, b) for p, b in files if p.exists() and (not only or p.name in only or p.stem in only)]
    if not files:
        print(f"no input: {SHARED} is absent")
        return
    print("| file | F | command | wall s | CPU s | stats wall s | imports s | numpy | scipy | numba+llvmlite "
          "| houghcore | kernels | first load s | the others s | rest CPU s |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    slow = []
    with tempfile.TemporaryDirectory() as tmp:
        for path, budget in files:
            argv = ["simplify", str(path), "-o", str(Path(tmp) / "out.obj")]
            argv += [] if budget is None else ["--kinds", "all", "--max-error", str(budget)]
            cmd = [sys.executable, "-m", "houghcore", *argv]
            runs = [_timed(cmd) for _ in range(repeat)]
            stats = min(_timed([sys.executable, "-m", "houghcore", "stats", str(path)])[0] for _ in range(repeat))
            best = None
            for _ in range(repeat):  # the probe with the least CPU
                probe_cmd = [sys.executable, "-X", "importtime", str(Path(__file__).resolve()), "--probe", *argv]
                _, _, done = timed(probe_cmd)
                if done.returncode:
                    raise RuntimeError(f"probe {path.name}: {last_error(done)}")
                got = json.loads(done.stdout.strip().splitlines()[-1])
                if best is None or got["cpu"] < best[0]["cpu"]:
                    best = got, _imports(done.stderr)
            got, imp = best
            loads = got["loads"]
            first = loads[0][2] if loads else 0.0
            others = sum(c for _, _, c in loads[1:])
            rest = got["cpu"] - sum(c for _, _, c in loads)
            setting = "default" if budget is None else "all, 0.1 %"
            whole = f"{min(w for w, _ in runs):.2f} | {min(c for _, c in runs):.2f} | {stats:.2f}"
            parts = [sum(imp.values()), imp["numpy"], imp["scipy"], imp["numba"] + imp["llvmlite"], imp["houghcore"]]
            print(
                f"| {path.name} | {load_mesh(path).n_faces:,} | {setting} | {whole} | "
                + " | ".join(f"{v:.2f}" for v in parts)
                + f" | {len(loads)} | {first:.2f} | {others:.2f} | {rest:.2f} |",
                flush=True,
            )
            slow.append((path.name, sorted(loads, key=lambda x: -x[2])[:6]))
    print("\nkernel first calls, CPU ms (the first of a run also initialises numba):")
    for name, loads in slow:
        print(f"- {name}: " + ", ".join(f"{k.removeprefix('houghcore.')} {1000 * c:.0f}" for k, _, c in loads))


def _timed(cmd: list[str]) -> tuple[float, float]:
    took, cpu, done = timed(cmd)
    if done.returncode:
        raise RuntimeError(f"{' '.join(cmd[:4])}: {last_error(done)}")
    return took, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--peer", type=Path, help=argparse.SUPPRESS)  # the CGAL process's own call
    ap.add_argument("--budget", type=float, default=DEFAULT_BUDGET, help=argparse.SUPPRESS)
    ap.add_argument("--startup", action="store_true", help="the start-up's phases instead (module notes)")
    ap.add_argument("--probe", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)  # a --startup probe's own call
    args = ap.parse_args()
    if args.peer is not None:
        sys.exit(peer(args.peer, args.budget))
    if args.probe is not None:
        sys.exit(probe(args.probe))
    if args.startup:
        startup(args.repeat, args.only)
        return
    try:
        import CGAL  # noqa: F401
    except ImportError:
        print("the cgal bindings are not installed (pip install .[bench]): nothing to compare")
        return
    files = shared_inputs(ORGANIC, DEFAULT_BUDGET, CAD_BUDGET, args.only)
    if not files:
        print(f"no input: {SHARED} is absent")
        return
    from houghcore.io.load import load_mesh

    print("| file | F | budget | ours s | CGAL s | ratio | ours CPU s | CGAL CPU s | CPU ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for path, budget in files:
            ours_cmd = [sys.executable, "-m", "houghcore", "simplify", str(path), "-o", str(Path(tmp) / "out.obj")]
            ours_cmd += ["--kinds", "all", "--max-error", str(budget)]
            peer_cmd = [sys.executable, str(Path(__file__).resolve()), "--peer", str(path), "--budget", str(budget)]
            ours, theirs = [], []
            for _ in range(args.repeat):  # alternating, so that load on the machine hits both alike
                ours.append(_timed(ours_cmd))
                theirs.append(_timed(peer_cmd))
            w0, w1 = min(w for w, _ in ours), min(w for w, _ in theirs)  # the best wall and the best CPU
            c0, c1 = min(c for _, c in ours), min(c for _, c in theirs)
            print(
                f"| {path.name} | {load_mesh(path).n_faces:,} | {100 * budget:g} % | {w0:.2f} | {w1:.2f} | "
                f"{w0 / w1:.1f} | {c0:.2f} | {c1:.2f} | {c0 / c1:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
