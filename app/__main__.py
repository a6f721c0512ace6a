"""``python -m app [MESH]`` (console script ``hough-simplify``): the viewer, or a headless figure.

Without output options the window opens (on the demo mesh when no MESH is given). With any
of ``--screenshot``, ``--grab-window``, ``--save-workspace`` or ``--export`` the same window
is built, everything is computed synchronously, the files are written and the process
exits 0 with no interaction. Bad input (a missing or malformed mesh or workspace, a bad
option, a grid too large, a peak that does not exist) prints ONE line on stderr and exits 2.

The interactive viewer autosaves its session (:mod:`app.model.autosave`) and at start offers to
restore one left by a viewer that was killed (:mod:`app.model.recovery`; ``--restore`` /
``--no-restore`` decide without asking). Figure mode never asks and never deletes an
autosave; with ``--restore`` it renders the newest one.
"""

from __future__ import annotations

import argparse
import os
import sys

from app import arguments

EXIT_USAGE = 2
PROG = "hough-simplify"
DPI = 300  # --dpi's default


class UsageError(Exception):
    """One line on stderr, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        raise UsageError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    from houghcore.parameters import OBJECTIVES, all_kinds

    p = _Parser(prog=PROG, description="Viewer/editor of the sphere Hough transform of face-normal lines.")
    p.add_argument("mesh", nargs="?", metavar="MESH", help="mesh to open (default: the built-in demo)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--cell-size", type=arguments.positive_float, metavar="S", help="cube edge s in mesh units")
    g.add_argument(
        "--resolution", type=arguments.int_in(1), metavar="N", help="cubes along the longest bounding-box edge"
    )
    p.add_argument(
        "--kind",
        choices=(*all_kinds(), "all"),
        help='primitive kind of the candidate list (default sphere; "all": one ranking of every kind)',
    )
    p.add_argument(
        "--max-error",
        type=arguments.positive_float,
        metavar="E",
        help="error budget, a fraction of the bounding-box diagonal (default 0.005), as houghcore's",
    )
    p.add_argument("--objective", choices=OBJECTIVES, help="bytes (default) or coverage, as houghcore's")
    p.add_argument(
        "--peak",
        type=arguments.int_in(1),
        metavar="K",
        help="show candidate K of the engine's ranking (1 = saves the most bytes)",
    )
    p.add_argument("--accept", action="store_true", help="accept the current candidate")
    p.add_argument(
        "--workspace", metavar="FILE", help="open a saved workspace (mesh, parameters, substitutions, camera)"
    )
    p.add_argument("--camera", choices=("isometric", "+x", "-x", "+y", "-y", "+z", "-z"), help="camera preset")
    p.add_argument("--up", choices=("z", "y"), help="the mesh axis shown upwards (default z; y for Y-up meshes)")
    p.add_argument("--screenshot", metavar="FILE", help="write the 3-D view (.png, .svg, .pdf) and exit")
    p.add_argument("--scale", type=arguments.int_in(1, 4), default=1, metavar="N", help="screenshot scale 1..4")
    p.add_argument(
        "--width",
        type=arguments.width,
        metavar="LENGTH",
        help="a figure of this physical width (3.5in, 8.9cm, 89mm): text in points, margins only for what is drawn",
    )
    p.add_argument(
        "--dpi", type=arguments.int_in(50, 2400), metavar="N", help="with --width: the image's dpi (default 300)"
    )
    p.add_argument("--transparent", action="store_true", help="transparent screenshot background")
    p.add_argument(
        "--no-scalar-bar",
        "--no-colorbar",
        dest="no_scalar_bar",
        action="store_true",
        help="leave the colour bars out of the screenshot",
    )
    p.add_argument(
        "--layers",
        type=arguments.layers,
        metavar="L1,L2,...",
        help="the layers shown (all others hidden), named as in the Layers panel, e.g. mesh,votes,peak-cube",
    )
    p.add_argument(
        "--opacity",
        type=arguments.opacity,
        action="append",
        default=[],
        metavar="LAYER=VALUE",
        help="opacity 0..1 of a layer (repeatable)",
    )
    p.add_argument(
        "--threshold",
        type=arguments.fraction,
        metavar="F",
        help="heat volume: show cubes with at least F x the largest vote",
    )
    p.add_argument("--volume-mode", choices=("cubes", "glyphs", "mip", "slices"), help="how the heat volume is drawn")
    p.add_argument("--legend", action="store_true", help="add a legend of the visible layers to the screenshot")
    p.add_argument(
        "--no-highlight",
        action="store_true",
        help="figure mode: the current candidate's faces are not highlighted in the mesh",
    )
    p.add_argument("--size", type=arguments.size, metavar="WxH", help="size of the 3-D view in pixels")
    p.add_argument("--grab-window", metavar="FILE", help="write the whole window, panels included (.png), and exit")
    p.add_argument("--save-workspace", metavar="FILE", help="write the workspace (.json) and exit")
    p.add_argument("--export", metavar="OUT.obj", help="write the simplified model (+ .primitives.json) and exit")
    r = p.add_mutually_exclusive_group()
    r.add_argument(
        "--restore",
        dest="restore",
        action="store_true",
        default=None,
        help="restore the autosave of a viewer that did not exit cleanly, without asking",
    )
    r.add_argument("--no-restore", dest="restore", action="store_false", help="discard such autosaves without asking")
    return p


def _headless(args) -> bool:
    return any((args.screenshot, args.grab_window, args.save_workspace, args.export))


def _check(args) -> None:
    if (args.scale != 1 or args.transparent or args.no_scalar_bar or args.legend or args.width) and not args.screenshot:
        raise UsageError(f"{PROG}: --scale, --width, --transparent, --no-colorbar and --legend need --screenshot")
    if args.accept and not _headless(args):
        raise UsageError(f"{PROG}: --accept needs an output option (--screenshot, --grab-window, ...)")
    if args.screenshot:
        from app.views.scene.screenshot import RASTER_SUFFIXES, VECTOR_SUFFIXES

        suffixes = RASTER_SUFFIXES + VECTOR_SUFFIXES
        if os.path.splitext(args.screenshot)[1].lower() not in suffixes:  # before any work, not after it
            raise UsageError(f"{PROG}: --screenshot writes {', '.join(suffixes)}; got {args.screenshot}")
    if args.grab_window and not args.grab_window.lower().endswith(".png"):
        raise UsageError(f"{PROG}: --grab-window writes PNG; expected a .png file, got {args.grab_window}")
    if args.restore and _headless(args) and (args.workspace or args.mesh):
        raise UsageError(
            f"{PROG}: in figure mode --restore renders the autosaved session; it excludes --workspace and MESH"
        )


def _prepare(args):
    """Check everything that can be checked before any window exists.

    Returns (Loaded, Workspace or None, cube size or None); raises the one-line errors.
    """
    from app.controllers import jobs
    from app.demo import demo_path
    from app.model import workspace as wsio
    from houghcore.io.export import ensure_not_input
    from houghcore.parameters import Parameters, make_grid

    ws = wsio.load(args.workspace) if args.workspace else None
    if args.restore:
        from app.model.recovery import restorable

        found = restorable()
        if found is None:
            raise wsio.WorkspaceError("--restore: there is no autosaved session to restore")
        ws = found.workspace
    path = args.mesh or (ws.mesh_path if ws is not None else str(demo_path()))
    for out in filter(None, (args.export, args.save_workspace, args.screenshot, args.grab_window)):
        if os.path.exists(path):
            ensure_not_input(out, path)
    loaded = jobs.load(path)
    if ws is not None:
        wsio.check_faces(ws, loaded.mesh.n_faces)
    cell = None
    if args.cell_size or args.resolution:
        grid = make_grid(loaded.mesh.bounds, Parameters(cell_size=args.cell_size, resolution=args.resolution))
        grid.check_memory(4)  # GridTooLargeError -> exit 2
        cell = grid.cell_size
    return loaded, ws, cell


def _engine_options(args, controller) -> None:
    """``--max-error`` and ``--objective`` into the parameters every engine run of the window
    starts from (a workspace's own, when one is opened, take precedence)."""
    from dataclasses import replace

    kw = {k: v for k, v in (("max_error", args.max_error), ("objective", args.objective)) if v is not None}
    if kw:
        controller.analysis.base_params = controller.analysis.params = replace(controller.analysis.base_params, **kw)


def _run_headless(args, window, cell_size) -> list[str]:
    """Apply the options to the (synchronous) window and write the outputs."""
    st, ctl = window.state, window.controller
    if "sha256 mismatch" in st.error:  # reported, not fatal
        print(f"{PROG}: warning: {st.error}", file=sys.stderr)
        st.error = ""
    ws_kind = getattr(args, "_ws", None) and args._ws.kind
    if args.kind or ws_kind:
        st.kind = args.kind or ws_kind
    if cell_size is not None:
        st.cell_size = cell_size
    if st.error:
        raise ValueError(st.error)
    if args.peak:
        if args.peak > len(st.peaks):
            where = "multi-scale" if ctl.analysis.fixed_cell is None else f"at s = {ctl.analysis.fixed_cell:.6g}"
            raise ValueError(f"--peak {args.peak}: there are {len(st.peaks)} {st.kind} candidates {where}")
        st.peak_index = args.peak - 1
    if args.accept and not ctl.edits.accept():
        raise ValueError(f"{st.kind} candidate {st.peak_index + 1} cannot be accepted ({st.error})")
    _apply_figure_settings(args, st)
    if args.up:
        st.up_axis = args.up
    if args.camera:
        ctl.display.camera_preset(args.camera)
    ws = getattr(args, "_ws", None)
    fig = dict(ws.figure) if ws is not None else {}
    scale = args.scale if args.scale != 1 else int(fig.get("scale", 1))
    legend = args.legend or bool(fig.get("legend", False))
    colorbar = not args.no_scalar_bar and bool(fig.get("colorbar", True))
    transparent = args.transparent or bool(fig.get("transparent", False))
    highlight = not args.no_highlight and bool(fig.get("highlight", True))
    width = args.width or fig.get("width")  # inches: a figure by physical size
    ctl.files.figure = {
        "size": list(window.scene.widget.size().toTuple()),
        "scale": scale,
        "legend": legend,
        "colorbar": colorbar,
        "transparent": transparent,
        "highlight": highlight,
    }
    if width:
        ctl.files.figure |= {"width": float(width), "dpi": int(args.dpi or fig.get("dpi") or DPI)}
    written = []
    if args.export:
        written += ctl.files.export(args.export)
    if args.save_workspace:
        ctl.files.save_workspace(args.save_workspace)
        written.append(args.save_workspace)
    from qtpy.QtWidgets import QApplication

    if not highlight:  # the next candidate's faces are no part of a figure of the normals or a sphere
        ctl.scene.set_face_state(hidden=st.removed_faces(), highlighted=None)
    ctl.scene.render()
    QApplication.processEvents()
    if args.screenshot:
        size = {k: ctl.files.figure[k] for k in ("width", "dpi") if k in ctl.files.figure}
        ctl.files.screenshot(
            args.screenshot, scale=scale, transparent=transparent, scalar_bar=colorbar, legend=legend, **size
        )
        written.append(args.screenshot)
    if args.grab_window:
        ctl.files.grab_window(window, args.grab_window)
        written.append(args.grab_window)
    return written


def _apply_figure_settings(args, st) -> None:
    """--layers, --opacity, --threshold, --volume-mode: assigned to the state (and so saved
    in the workspace, from which the figure is rebuilt alone)."""
    from dataclasses import replace

    layers = dict(st.layers)
    if args.layers is not None:
        layers = {n: replace(s, visible=n in args.layers) for n, s in layers.items()}
    for name, value in args.opacity:
        layers[name] = replace(layers[name], opacity=value)
    st.layers = layers
    if args.threshold is not None:
        st.volume_threshold = args.threshold
    if args.volume_mode:
        st.volume_mode = args.volume_mode


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
        _check(args)
    except UsageError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_USAGE
    from qtpy.QtCore import QCoreApplication

    from app.model.workspace import WorkspaceError
    from houghcore.io.errors import MeshError
    from houghcore.vote.grid import GridTooLargeError

    QCoreApplication.setOrganizationName(PROG)  # before any QApplication: the autosave folder
    QCoreApplication.setApplicationName(PROG)  # (QStandardPaths.AppDataLocation) depends on them
    headless = _headless(args)
    try:
        if headless:
            loaded, ws, cell = _prepare(args)
            args._ws = ws
            if ws is not None and not args.size and ws.figure.get("size"):
                args.size = tuple(int(v) for v in ws.figure["size"])
        else:
            loaded = ws = cell = None
            if args.mesh and not os.path.isfile(args.mesh):
                raise MeshError(args.mesh, "no such file")
        from qtpy.QtWidgets import QApplication

        app = QApplication.instance() or QApplication(sys.argv[:1])
        from app.views import gc_guard
        from app.views.main_window import create_window

        gc_guard.install(app)  # cyclic garbage is freed on this thread only

        window = create_window(synchronous=headless, autosave=not headless, confirm_unsaved=not headless)
        _engine_options(args, window.controller)
        if args.size:
            window.scene.widget.setFixedSize(*args.size)
            window.adjustSize()
        window.show()
        if headless:
            try:
                window.controller.show_loaded(loaded, restore=ws)
                written = _run_headless(args, window, cell)
            finally:
                window.close()
                window.deleteLater()
            print("wrote " + ", ".join(written))
            return 0
        _autosave_on_crash(window)
        from app.model.recovery import policy_from, recover

        try:
            restoring = recover(window, policy=policy_from(args.restore))
        except OSError as exc:  # an unreadable autosave folder: start anyway
            window.state.error = f"autosave: {' '.join(str(exc).split())}"
            restoring = False
        if not restoring:
            _open_interactive(args, window)
        code = app.exec()
        _exit_now_if_abandoned(code)
        return code
    except (MeshError, WorkspaceError, GridTooLargeError, ValueError, OSError) as exc:
        print(f"{PROG}: {' '.join(str(exc).split()) or type(exc).__name__}", file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print(f"{PROG}: not enough memory for this grid (use a larger cube size)", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


def _exit_now_if_abandoned(code: int) -> None:
    """Closing during a vote abandoned it (:meth:`app.controllers.workers.Runner.abandon`): the session is
    already cleaned up, so end the process now instead of waiting for the vote to finish."""
    from app.controllers.workers import abandoned_running

    if abandoned_running():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def _autosave_on_crash(window) -> None:
    """An exception escaping a Qt slot: report it in the status bar and autosave at once."""
    previous = sys.excepthook

    def hook(kind, exc, tb):
        previous(kind, exc, tb)
        if not issubclass(kind, Exception):
            return
        try:
            window.state.error = f"internal error: {' '.join(str(exc).split()) or kind.__name__}"
            if window.autosaver is not None:
                window.autosaver.flush()
        except Exception:  # noqa: BLE001 - never fail inside the excepthook
            pass

    sys.excepthook = hook


def _open_interactive(args, window) -> None:
    from app.demo import demo_path
    from app.model.workspace import Workspace

    st = window.state  # the display flags, as in figure mode (a workspace's own come after)
    if args.kind:
        st.kind = args.kind
    if args.up:
        st.up_axis = args.up
    _apply_figure_settings(args, st)
    if args.workspace:
        window.open_path(args.workspace)
        return
    path = os.fspath(args.mesh or demo_path())
    if args.cell_size or args.peak:  # applied once the mesh is loaded
        window.controller.open(path, restore=Workspace(path, cell_size=args.cell_size, peak_index=(args.peak or 1) - 1))
    else:
        window.open_path(path)
    if args.resolution or args.camera:
        print(f"{PROG}: note: --resolution and --camera apply in figure mode only", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
