"""The sub-commands: ``stats``, ``detect``, ``simplify``, ``decode``, ``table``, ``report``, ``curve``
and ``accumulate``, each ``cmd_NAME(args, out) -> exit code``, over the one pipeline the viewer
runs too (:mod:`houghcore.pipeline`, :mod:`houghcore.detectors.engine`)."""

from __future__ import annotations

import json
import os
import sys

from houghcore.cli.parser import EXIT_USAGE


def _params(args):
    from houghcore.parameters import Parameters

    kinds = tuple(getattr(args, "kinds", ("sphere",)))
    caps = {k: getattr(args, k + "s" if k != "torus" else "tori", 0) for k in ("cylinder", "plane", "cone", "torus")}
    for kind, count in caps.items():
        if count and kind not in kinds:
            kinds += (kind,)
    return Parameters(
        cell_size=getattr(args, "cell_size", None),
        resolution=getattr(args, "resolution", None),
        spheres=getattr(args, "spheres", 0),
        area_weighted=getattr(args, "area_weighted", False),
        origin=tuple(args.origin) if getattr(args, "origin", None) else None,
        shape=tuple(args.shape) if getattr(args, "shape", None) else None,
        kinds=kinds,
        cylinders=caps["cylinder"],
        planes=caps["plane"],
        cones=caps["cone"],
        tori=caps["torus"],
        max_error=getattr(args, "max_error", None),
        objective=getattr(args, "objective", "bytes"),
        rest=getattr(args, "rest", "keep"),
    )


def _load(path: str):
    from houghcore.io.load import load_mesh

    return load_mesh(path)


def _detect(mesh, params, label: str):
    """:func:`houghcore.detectors.engine.run` with a progress bar."""
    from houghcore.cli.progress import Progress
    from houghcore.detectors.engine import run

    with Progress(f"{label}: primitives") as prog:
        return run(mesh, params, progress=prog)


def _detection_json(mesh, result) -> dict:
    from houghcore.io.load import mesh_stats

    ctx = result.state.context
    prims = result.primitives
    d = {
        "mesh": mesh_stats(mesh).as_dict(),
        "budget": result.budget,
        "budget_units": result.budget * float(mesh.diagonal),
        "rule": result.rule,
        "kinds": list(ctx.kinds),
        "grids": [g.as_dict() for g in result.state.memory.get("sphere", {}).get("grids", [])],
        "degenerate_faces": ctx.frames.n_degenerate,
        "triangulated_polygons": mesh.triangulated,
    }
    if d["grids"]:
        d["grid"] = d["grids"][-1] if len(d["grids"]) > 1 else d["grids"][0]
    from houghcore.kinds import KINDS
    from houghcore.parameters import all_kinds

    for kind in all_kinds():  # every kind's list, empty when not asked for
        d[KINDS[kind].plural_name] = [KINDS[kind].as_json(p) for p in prims if p.kind == kind]
    d["steps"] = [c.as_dict() for c in result.steps]
    return d


def _print_primitives(mesh, result, out) -> None:
    ctx = result.state.context
    print(
        f"budget: {100 * result.budget:g} % of the diagonal ({result.budget * mesh.diagonal:.6g} units); "
        f"kinds {','.join(ctx.kinds)}; objective {ctx.objective}; fit rule {result.rule}"
        + ("; rest decimated within the budget (the hybrid)" if ctx.params.rest == "decimate" else ""),
        file=out,
    )
    for g in result.state.memory.get("sphere", {}).get("grids", []):
        print(
            f"grid: cube {g.cell_size:.6g}, shape {g.shape[0]}x{g.shape[1]}x{g.shape[2]}, "
            f"origin ({', '.join(f'{v:.6g}' for v in g.origin)})",
            file=out,
        )
    if ctx.frames.n_degenerate:
        print(f"zero-area faces left out of voting: {ctx.frames.n_degenerate}", file=out)
    if not result.primitives:
        print("no primitive found within the budget that pays", file=out)
    seen: dict = {}
    for c in result.steps:
        seen[c.kind] = seen.get(c.kind, 0) + 1
        prov = c.provenance
        extra = (
            f" votes {prov['votes']:.0f} cell {prov['cell']} cube {prov['cell_size']:.6g}"
            if {"votes", "cell", "cell_size"} <= prov.keys()  # a vote's peak (the sphere's)
            else ""
        )
        both = "" if c.hausdorff is None else f" (its vertices; its faces' Hausdorff {100 * c.hausdorff:.3f} %)"
        print(
            f"{c.kind} {seen[c.kind]}: {_describe(c.primitive)} faces {len(c.faces)} saves {c.bytes_saved} B net "
            f"({c.own_bytes} B line), error {100 * c.error:.3f} % of the diagonal{both}{extra}",
            file=out,
        )


def _describe(p) -> str:
    """A primitive's parameters in words (its exact line is in the written OBJ): its kind's."""
    from houghcore.kinds import KINDS

    kind = KINDS.get(p.kind)
    return kind.describe(p) if kind is not None else p.obj_line("%.6g")


def cmd_stats(args, out) -> int:
    from houghcore.io.load import mesh_stats

    mesh = _load(args.mesh)
    st = mesh_stats(mesh)
    if args.json:
        print(json.dumps(st.as_dict()), file=out)
    else:
        print(
            f"{args.mesh}: V {st.vertices:,}  E {st.edges:,}  F {st.faces:,}  bytes {st.bytes:,}"
            + (f"  ({mesh.triangulated} polygons triangulated)" if mesh.triangulated else ""),
            file=out,
        )
    return 0


def cmd_detect(args, out) -> int:
    mesh = _load(args.mesh)
    result = _detect(mesh, _params(args), args.mesh)
    if args.json:
        print(json.dumps(_detection_json(mesh, result)), file=out)
    else:
        _print_primitives(mesh, result, out)
    return 0


def cmd_simplify(args, out) -> int:
    if len(args.meshes) > 1 or args.scheduler:
        return _simplify_batch(args, out)
    return _simplify_one(args, args.meshes[0], out)


def _simplify_one(args, path: str, out) -> int:
    """One mesh, in this process, with the detection printed in full."""
    from houghcore.io.export import ensure_not_input, write_simplified
    from houghcore.pipeline import simplify, table_row

    for target in filter(None, (args.output, args.preview)):
        ensure_not_input(target, path)  # before the detection runs; write_simplified checks again
    mesh = _load(path)
    params = _params(args)
    result = _detect(mesh, params, path)
    simp = simplify(mesh, result.primitives, rest=params.rest, budget=result.budget, rule=result.rule)
    written = write_simplified(args.output, mesh, simp, parameters=params.as_dict(), preview=args.preview)
    side = written["sidecar"]
    row = table_row(mesh, simp)
    if args.json:
        d = _detection_json(mesh, result)
        d.update(table=row.as_dict(), output=args.output, sidecar=side, preview=args.preview)
        if simp.choice is not None:
            d["hybrid"] = simp.choice.as_dict()
        print(json.dumps(d), file=out)
    else:
        _print_primitives(mesh, result, out)
        if simp.choice is not None:
            print(simp.choice.summary(), file=out)
        b, a = row.before, row.after
        print(
            f"before: V {b.vertices:,} E {b.edges:,} F {b.faces:,} bytes {b.bytes:,}"
            + (f" (file: V {row.file_vertices:,}, bytes {row.file_bytes:,})" if row.file_bytes is not None else ""),
            file=out,
        )
        print(
            f"after:  V {a.vertices:,} E {a.edges:,} F {a.faces:,} bytes {a.bytes:,} "
            f"({row.decrease('bytes'):.2f} % smaller)",
            file=out,
        )
        print(f"wrote {args.output} and {side}" + (f" and {args.preview}" if args.preview else ""), file=out)
    return 0


def _simplify_batch(args, out) -> int:
    """Several meshes (or a cluster): one task each, a Table I (or one JSON object) at the end."""
    from houghcore.assess.metrics import format_table
    from houghcore.cli.batch import plan_outputs, run_simplify_task, table_row_from_dict
    from houghcore.io.export import PREVIEW_FORMATS, ensure_not_input

    if len(args.meshes) == 1:  # --scheduler with one mesh: OUT is the .obj, as ever
        plan = [(args.output, args.preview)]
        for target in filter(None, plan[0]):
            ensure_not_input(target, args.meshes[0])
    else:
        if not os.path.isdir(args.output):
            raise ValueError(f"with several meshes -o must be an existing directory, got {args.output}")
        ext = None
        if args.preview:
            ext = args.preview.lower().removeprefix(".")
            if "." + ext not in PREVIEW_FORMATS:
                raise ValueError(
                    "with several meshes --preview is a format, one of "
                    f"{', '.join(f[1:] for f in PREVIEW_FORMATS)}; got {args.preview!r}"
                )
        plan = plan_outputs(args.meshes, args.output, preview_ext=ext)
    params = _params(args).as_dict()
    items = [
        (path, os.fspath(obj), params, os.fspath(prev) if prev else None)
        for path, (obj, prev) in zip(args.meshes, plan)
    ]
    results = _run_tasks(run_simplify_task, items, args, "simplify")
    done = [r.value for r in results if r.ok]
    failed = [r for r in results if not r.ok]
    if args.json:
        print(json.dumps({"results": done, "failed": [{"file": r.file, "error": r.error} for r in failed]}), file=out)
    else:
        for d in done:
            print(
                f"wrote {d['output']} and {d['sidecar']}" + (f" and {d['preview']}" if d["preview"] else ""), file=out
            )
        out.write(format_table([table_row_from_dict(d["table"]) for d in done], "md"))
    return EXIT_USAGE if failed else 0


def _run_tasks(fn, items, args, label: str) -> list:
    """:func:`houghcore.cli.batch.run_batch` with a files bar; each failed file reported on one line."""
    from houghcore.cli.batch import auto_jobs, run_batch
    from houghcore.cli.progress import Progress

    jobs = args.jobs if args.jobs is not None else auto_jobs([it[0] for it in items])
    with Progress(label, unit="files") as prog:
        results = run_batch(fn, items, jobs=jobs, scheduler=args.scheduler, progress=prog)
    for r in results:
        if not r.ok:
            print(f"houghcore: {r.error} (skipped)", file=sys.stderr)
    return results


def cmd_table(args, out) -> int:
    from houghcore.assess.metrics import format_table
    from houghcore.cli.batch import run_table_task

    params = _params(args).as_dict()
    items = [(path, params, True) if args.error else (path, params) for path in args.meshes]
    results = _run_tasks(run_table_task, items, args, "table")
    out.write(format_table([r.value for r in results if r.ok], args.format))
    if args.format == "md":
        from houghcore.parameters import budget_of

        print(f"\nBudget: {100 * budget_of(_params(args)):g} % of the bounding-box diagonal per primitive.", file=out)
    return EXIT_USAGE if any(not r.ok for r in results) else 0


def _output_stems(args, what: str):
    """The output directory (made) and one file stem per input mesh, unique across the inputs."""
    from pathlib import Path

    from houghcore.cli.batch import plan_outputs

    out_dir = Path(args.output)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{args.output}: cannot make the {what} directory ({exc.strerror or exc})") from None
    return out_dir, [obj.name[: -len(".simplified.obj")] for obj, _ in plan_outputs(args.meshes, out_dir)]


def cmd_report(args, out) -> int:

    from houghcore.assess.report import report_text
    from houghcore.cli.batch import run_report_task
    from houghcore.io.atomic import atomic_write_text

    params = _params(args)
    out_dir, stems = _output_stems(args, "report")
    items = [(path, params.as_dict(), str(out_dir), stem) for path, stem in zip(args.meshes, stems)]
    results = [r.value for r in _run_tasks(run_report_task, items, args, "report") if r.ok]
    target = out_dir / "report.md"
    atomic_write_text(target, report_text([row for row, _ in results], [sec for _, sec in results], params))
    print(f"wrote {target} ({len(results)} of {len(items)} meshes)", file=out)
    return EXIT_USAGE if len(results) < len(items) else 0


def cmd_curve(args, out) -> int:

    from houghcore.assess.curve import DEFAULT_BUDGETS, write_curve
    from houghcore.vote.grid import GridTooLargeError

    out_dir, stems = _output_stems(args, "output")
    failed = 0
    for path, stem in zip(args.meshes, stems):
        try:
            points, files = write_curve(
                path, out_dir, args.budgets or DEFAULT_BUDGETS, kinds=args.kinds, stem=stem, rest_mode=args.rest
            )
        except (ValueError, OSError, MemoryError, GridTooLargeError) as exc:
            failed += 1
            from houghcore.cli.batch import error_message

            print(
                f"houghcore: {error_message(exc, path)}" + (" (skipped)" if len(args.meshes) > 1 else ""),
                file=sys.stderr,
            )
            continue
        print(f"wrote {', '.join(map(str, files))} ({len(points)} models)", file=out)
    return EXIT_USAGE if failed else 0


def cmd_accumulate(args, out) -> int:
    from houghcore.io.atomic import atomic_write_npy
    from houghcore.parameters import make_grid
    from houghcore.pipeline import accumulate
    from houghcore.vote.normals import face_frames

    mesh = _load(args.mesh)
    grid = make_grid(mesh.bounds, _params(args))
    grid.check_memory(4)
    votes = accumulate(face_frames(mesh.vertices, mesh.faces), grid)
    atomic_write_npy(args.output, votes)
    print(
        f"wrote {args.output}: votes of shape {votes.shape}, max {int(votes.max())}, cube {grid.cell_size:.6g}",
        file=out,
    )
    return 0


def _closure(got: dict) -> str:
    """What ``decode`` says of the rebuilt mesh's closure: a solid only when it is closed,
    consistently wound and faces out."""
    if not got["watertight"]:
        return "not watertight"
    if not got["winding_consistent"]:
        return "watertight, but its faces' winding is inconsistent"
    return "watertight" if got["volume"] > 0 else "watertight, but inside out (negative volume)"


def cmd_decode(args, out) -> int:
    from houghcore.io.decoded import decode

    got = decode(args.mesh, args.output, segments=args.segments)
    if args.json:
        print(json.dumps(got), file=out)
    else:
        print(
            f"wrote {got['output']}: V {got['vertices']:,} F {got['faces']:,} from {got['primitives']} primitives, "
            + _closure(got)
            + (
                "; no budget recorded, loops not checked"
                if got["budget"] is None
                else f"; loops within the file's budget ({100 * got['budget']:g} % of the diagonal), "
                f"fit rule {got['rule']}"
            ),
            file=out,
        )
    return 0


COMMANDS = {
    "stats": cmd_stats,
    "detect": cmd_detect,
    "simplify": cmd_simplify,
    "decode": cmd_decode,
    "table": cmd_table,
    "report": cmd_report,
    "curve": cmd_curve,
    "accumulate": cmd_accumulate,
}
