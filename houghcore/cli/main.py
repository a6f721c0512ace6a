"""Command line: ``python -m houghcore {stats,detect,simplify,decode,table,report,curve,accumulate}``.

User errors (missing or malformed file, bad option, a grid too big for memory) print one line
on stderr naming the file and the problem and exit with code 2, never a traceback.

``table`` and ``simplify`` over several meshes run one task per mesh on ``--jobs N`` worker
processes (default: every core) or on a dask.distributed cluster (``--scheduler ADDRESS``),
see :mod:`houghcore.cli.batch`: results in input order, a bad file reported on one line and
skipped, exit code 2 when any file failed.
"""

from __future__ import annotations

import os
import sys

from houghcore.cli.commands import COMMANDS
from houghcore.cli.parser import EXIT_USAGE, UsageError, build_parser


def _message(exc: BaseException, path: str | None) -> str:
    from houghcore.cli.batch import error_message

    return error_message(exc, path)


def _escape_unencodable(stream) -> None:
    """Let ``stream`` print what its encoding cannot hold backslash-escaped, as stderr does:
    a path on a legacy console or with PYTHONIOENCODING=ascii must not fail a valid file."""
    if getattr(stream, "errors", None) == "strict" and hasattr(stream, "reconfigure"):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (ValueError, OSError):  # io.UnsupportedOperation is both
            pass


def main(argv=None, out=None) -> int:
    if out is None:  # the process's own stdout
        out = sys.stdout
        _escape_unencodable(out)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_USAGE
    path = getattr(args, "mesh", None)
    if args.command == "simplify" and len(args.meshes) == 1:
        path = args.meshes[0]
    try:
        return _run(args, out, path)
    except BrokenPipeError:  # `houghcore detect ... | head`
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115  (for the rest of the process)
        except OSError:
            pass
        return 0


def _run(args, out, path) -> int:
    from houghcore.cli.batch import SchedulerError
    from houghcore.io.errors import MeshError
    from houghcore.vote.grid import GridTooLargeError

    try:
        return COMMANDS[args.command](args, out)
    except BrokenPipeError:
        raise
    except (MeshError, GridTooLargeError, ValueError, OSError, MemoryError, SchedulerError) as exc:
        print(f"houghcore: {_message(exc, path)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("houghcore: interrupted", file=sys.stderr)
        return 130
