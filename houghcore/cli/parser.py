"""The command line's arguments: one sub-command per step, options checked as they are parsed (a bad
value is a one-line usage error, exit code 2). Imports nothing heavy: ``houghcore --help``
loads neither numba nor scipy."""

from __future__ import annotations

import argparse

EXIT_USAGE = 2


class UsageError(Exception):
    """A user error: one line on stderr, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not usage + message
        raise UsageError(f"{self.prog}: {message}")


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}")
    return v


def _kinds(text: str) -> tuple:
    from houghcore.parameters import all_kinds, check_kinds

    try:
        return check_kinds(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected some of {','.join(all_kinds())} or all, got {text!r}") from None


def _budgets(text: str) -> tuple:
    try:
        values = tuple(float(t) for t in text.split(",") if t.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(0 < v <= 1 for v in values):
        raise argparse.ArgumentTypeError(f"expected fractions of the diagonal in (0, 1], got {text!r}")
    return tuple(dict.fromkeys(values))


def _grid_options(p: argparse.ArgumentParser, *, required: bool = False) -> None:
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--cell-size", type=_positive_float, metavar="S", help="cube edge s in mesh units")
    g.add_argument(
        "--resolution", type=_positive_int, metavar="N", help="cubes along the longest bounding-box edge (default 48)"
    )


def _detect_options(p: argparse.ArgumentParser) -> None:
    from houghcore.parameters import DEFAULT_MAX_ERROR

    _grid_options(p)
    p.add_argument(
        "--kinds",
        type=_kinds,
        default=("sphere",),
        metavar="KIND,...",
        help="primitive kinds, some of sphere,cylinder,plane,cone,torus, or all (default sphere, the paper's)",
    )
    p.add_argument(
        "--max-error",
        type=_positive_float,
        metavar="E",
        help="error budget, a fraction of the bounding-box diagonal: no primitive whose own Hausdorff "
        "error exceeds it is taken, and each takes every connected face within it "
        f"(default {DEFAULT_MAX_ERROR:g}, i.e. {100 * DEFAULT_MAX_ERROR:g} %%)",
    )
    p.add_argument(
        "--objective",
        choices=("bytes", "coverage"),
        default="bytes",
        help="bytes (default, the paper's): each primitive must make the file smaller, the largest "
        "saving first; coverage: every primitive within the budget, the most faces first "
        "(shape detection, as RANSAC)",
    )
    p.add_argument(
        "--spheres",
        type=_positive_int,
        default=0,
        metavar="K",
        help="at most K spheres (default: as many as pay; the paper's Table I is 1)",
    )
    p.add_argument(
        "--cylinders",
        type=_positive_int,
        default=0,
        metavar="K",
        help="at most K cylinders (implies the kind; default: as many as pay)",
    )
    p.add_argument(
        "--planes",
        type=_positive_int,
        default=0,
        metavar="K",
        help="at most K planes (implies the kind; default: as many as pay)",
    )
    for flag, kind in (("--cones", "cones"), ("--tori", "tori")):
        p.add_argument(
            flag,
            type=_positive_int,
            default=0,
            metavar="K",
            help=f"at most K {kind} (implies the kind; default: as many as pay)",
        )
    p.add_argument("--area-weighted", action="store_true", help="weight each face's vote by its area")
    _rest_option(p)


def _rest_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--rest",
        choices=("keep", "decimate"),
        default="keep",
        help="the faces no primitive takes: keep (default, the paper's) writes them as they are; "
        "decimate (the hybrid) decimates them within the budget, the primitives' loops locked, "
        "and takes a primitive only where it saves bytes against decimating its faces",
    )


def _batch_options(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--jobs",
        type=_positive_int,
        metavar="N",
        help="worker processes, one mesh each (default: every core when the inputs "
        "total 8 MiB or more, else 1: in this process)",
    )
    g.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the meshes on this dask.distributed scheduler (needs hough-simplify[dask])",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="houghcore",
        description="Hough transforms of face normals: detect spheres, cylinders "
        "and planes in triangle meshes within an error budget and replace their faces by them.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("stats", help="V, E, F and file bytes of a mesh")
    p.add_argument("mesh")
    p.add_argument("--json", action="store_true")
    p = sub.add_parser("detect", help="find spheres")
    p.add_argument("mesh")
    _detect_options(p)
    p.add_argument("--json", action="store_true")
    p = sub.add_parser("simplify", help="replace the spheres' faces and write the simplified OBJ")
    p.add_argument("meshes", nargs="+", metavar="MESH")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="one MESH: the .obj to write; several: an existing directory, each result "
        "written as OUT/<stem>.simplified.obj",
    )
    _detect_options(p)
    p.add_argument(
        "--preview",
        metavar="OUT.glb|EXT",
        help="also write a mesh with each sphere tessellated: one MESH, its path; several, "
        "its format (glb, ply, obj, stl), written as OUT/<stem>.preview.EXT",
    )
    _batch_options(p)
    p.add_argument("--json", action="store_true")
    p = sub.add_parser(
        "decode",
        help="rebuild a triangle mesh from a simplified OBJ alone: the kept faces and "
        "each primitive tessellated inside its loops, welded along them",
    )
    p.add_argument("mesh", metavar="SIMPLIFIED.obj")
    p.add_argument("-o", "--output", required=True, metavar="REBUILT.(ply|obj|stl|glb)")
    p.add_argument(
        "--segments",
        type=_positive_int,
        default=None,
        metavar="N",
        help="edges per full turn of a primitive's smallest radius of curvature (default: as many as keep "
        "its triangles within a tenth of the file's budget, 12 to 512; 48 for a file that records none)",
    )
    p.add_argument("--json", action="store_true")
    p = sub.add_parser("table", help="the paper's Table I over several meshes")
    p.add_argument("meshes", nargs="+", metavar="MESH")
    _detect_options(p)
    _batch_options(p)
    p.add_argument("--format", choices=("md", "csv", "json"), default="md")
    p.add_argument(
        "--error",
        action="store_true",
        help="add Hausdorff and RMS error columns (%% of the diagonal) and quadric decimation's "
        "at equal bytes (off by default: seconds per mesh)",
    )
    p = sub.add_parser("report", help="Table I with error columns and the paper's figures, as DIR/report.md")
    p.add_argument("meshes", nargs="+", metavar="MESH")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="directory to write (created)")
    _detect_options(p)
    _batch_options(p)
    p = sub.add_parser(
        "curve",
        help="bytes against Hausdorff error of primitives, decimation and both, as DIR/<stem>.curve.{csv,png,pdf}",
    )
    p.add_argument("meshes", nargs="+", metavar="MESH")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="directory to write (created)")
    p.add_argument(
        "--budgets",
        type=_budgets,
        default=None,
        metavar="E,...",
        help="error budgets, fractions of the bounding-box diagonal (default 0.001,0.002,0.005,0.01,0.02,0.05)",
    )
    p.add_argument(
        "--kinds",
        type=_kinds,
        default=("sphere", "cylinder", "plane"),
        metavar="KIND,...",
        help="primitive kinds, some of sphere,cylinder,plane (default all)",
    )
    _rest_option(p)
    p = sub.add_parser("accumulate", help="save the vote grid as .npy")
    p.add_argument("mesh")
    _grid_options(p, required=True)
    p.add_argument("--origin", type=float, nargs=3, metavar=("X", "Y", "Z"))
    p.add_argument("--shape", type=_positive_int, nargs=3, metavar=("NX", "NY", "NZ"))
    p.add_argument("-o", "--output", required=True, metavar="VOTES.npy")
    return parser
