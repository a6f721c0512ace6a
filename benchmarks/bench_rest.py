"""What ``--rest decimate`` adds to ``simplify`` (issue 16: at most 20 %): the whole process of
``houghcore simplify`` with ``--rest keep`` and with ``--rest decimate`` side by side, on the
shared meshes at the default budget and the CAD parts at ``--kinds all --max-error 0.001``.

Run ``python benchmarks/bench_rest.py`` (``--repeat`` runs of each, in turn, the best kept, default 3;
``--only`` file names). For each file it prints both wall times and both CPU times (all
threads; the steadier figure on a shared machine), their ratios, and what the hybrid wrote
(the choice line ``simplify`` prints). Each run is a fresh process, as a user
runs it: start-up, the JIT cache, the detection (priced for the rest each mode keeps), the
rest's decimation and the check of the file against plain decimation. Benchmarks print
figures; they are not tests.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from _shared import SHARED, last_error, shared_inputs, timed

ORGANIC = ["cow.obj", "spot.obj", "penguin.obj", "human_man.obj"]


def _run(path: Path, extra: list[str], rest: str, out: Path) -> tuple[float, float, str]:
    """Wall and CPU seconds of one fresh process (CPU: all its threads; on a shared machine
    the steadier of the two) and the choice line it printed."""
    cmd = [sys.executable, "-m", "houghcore", "simplify", str(path), "-o", str(out), *extra, "--rest", rest]
    took, cpu, done = timed(cmd)
    if done.returncode:
        return float("nan"), float("nan"), last_error(done)
    said = [ln for ln in done.stdout.splitlines() if ln.startswith(("hybrid kept", "the "))]
    return took, cpu, said[0] if said else ""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*")
    args = ap.parse_args()
    files = shared_inputs(ORGANIC, [], ["--kinds", "all", "--max-error", "0.001"], args.only)
    if not files:
        print(f"no input: {SHARED} is absent")
        return
    print("| file | keep s | decimate s | ratio | keep CPU s | decimate CPU s | CPU ratio | the file |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for path, extra in files:
            times: dict = {"keep": [], "decimate": []}
            cpus: dict = {"keep": [], "decimate": []}
            said = ""
            for _ in range(args.repeat):  # the two modes in turn: a drift of the machine's speed hits both
                for rest in ("keep", "decimate"):
                    took, used, line = _run(path, extra, rest, Path(tmp) / f"{path.stem}_{rest}.obj")
                    times[rest].append(took)
                    cpus[rest].append(used)
                    said = line if rest == "decimate" else said
            best = {k: min(v) for k, v in times.items()}
            cpu = {k: min(v) for k, v in cpus.items()}
            what = said.split(":")[0] if said else ""
            print(
                f"| {path.name} | {best['keep']:.2f} | {best['decimate']:.2f} | "
                f"{best['decimate'] / best['keep']:.2f} | {cpu['keep']:.2f} | {cpu['decimate']:.2f} | "
                f"{cpu['decimate'] / cpu['keep']:.2f} | {what} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
