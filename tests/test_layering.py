"""houghcore stays free of any GUI import and starts fast."""

import ast
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import houghcore

GUI = {"PySide6", "pyvista", "pyvistaqt", "vtk", "vtkmodules", "superqt", "qtpy", "app", "matplotlib"}
#: matplotlib (Agg, imported inside functions) draws the report's figures and the rate-distortion
#: curve, in report.py and curve.py only.
ALLOWED = {"assess/_figures.py": {"matplotlib"}, "assess/report.py": {"mpl_toolkits"}}
ROOT = Path(houghcore.__file__).parent


def _modules():
    return sorted(p for p in ROOT.rglob("*.py") if "__pycache__" not in p.parts)


def test_no_module_of_houghcore_imports_a_gui_package():
    offenders = []
    for path in _modules():
        name = path.relative_to(ROOT).as_posix()
        for node in ast.walk(ast.parse(path.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else ([node.module] if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 else [])
            )
            offenders += [
                f"{name}: {n}" for n in names if n.split(".")[0] in GUI and n.split(".")[0] not in ALLOWED.get(name, ())
            ]
    assert offenders == []


def test_importing_every_module_loads_no_gui_package():
    mods = [m.name for m in pkgutil.walk_packages(houghcore.__path__, "houghcore.") if not m.name.endswith("__main__")]
    assert len(mods) > 40
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in mods)
        + f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {sorted(GUI)!r})\nprint(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_help_imports_neither_numba_nor_scipy():
    code = (
        "import sys\nfrom houghcore.cli.main import build_parser\nbuild_parser().format_help()\n"
        "print(sorted(m for m in ('numba', 'scipy', 'trimesh') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_parsing_a_command_line_imports_no_array_library():
    """Nothing heavy before parsing: a ``simplify`` line with every option the budget and grid
    take is parsed with the standard library and the command line's own modules alone (its
    defaults come from :mod:`houghcore.parameters`, which loads numpy only to build a grid)."""
    code = (
        "import sys\nfrom houghcore.cli.main import build_parser\n"
        "args = build_parser().parse_args(['simplify', 'm.obj', '-o', 'x.obj', '--max-error', '0.001',"
        " '--resolution', '32', '--objective', 'coverage', '--rest', 'decimate'])\n"
        "assert args.max_error == 0.001 and args.resolution == 32, args\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'scipy', 'numba', 'trimesh')))\n"
        "print(sorted(m for m in sys.modules if m.startswith('houghcore.')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    heavy, ours = out.stdout.strip().splitlines()
    assert heavy == "[]"
    assert ours == str(["houghcore.cli", "houghcore.cli.commands", "houghcore.cli.main", "houghcore.cli.parser",
                        "houghcore.parameters"])  # fmt: skip


@pytest.mark.parametrize("module", sorted(ALLOWED))
def test_report_imports_matplotlib_only_inside_functions(module):
    tree = ast.parse((ROOT / module).read_text())
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    names = [a.name for n in top if isinstance(n, ast.Import) for a in n.names] + [
        n.module for n in top if isinstance(n, ast.ImportFrom) and n.module
    ]
    assert not [n for n in names if n.split(".")[0] in {"matplotlib", "mpl_toolkits"}]


def test_every_numba_kernel_is_cached_on_disk():
    """Each test process (and each CLI subprocess) loads the kernels the first compiled: a kernel
    without ``cache=True`` would compile again in every one of them."""
    uncached, kernels = [], 0
    for path in _modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.FunctionDef):
                continue
            for dec in node.decorator_list:
                call = dec if isinstance(dec, ast.Call) else None
                name = call.func if call else dec
                name = getattr(name, "id", getattr(name, "attr", ""))
                if name in ("njit", "jit", "vectorize", "guvectorize"):
                    kernels += 1
                    cached = call is not None and any(
                        k.arg == "cache" and getattr(k.value, "value", False) is True for k in call.keywords
                    )
                    if not cached:
                        uncached.append(f"{path.relative_to(ROOT)}:{node.name}")
    assert kernels > 40 and uncached == []


@pytest.mark.slow
def test_each_kernel_is_loaded_in_one_specialisation():
    """A whole run (every kind on a machined part, the spheres on two round meshes, each
    simplified) calls each numba kernel with arguments of one type: a kernel called with a
    read-only array here and a writeable one there loads (or compiles) twice
    (:mod:`houghcore._kernel_args`)."""
    code = """
import sys
from numba.core.registry import CPUDispatcher
from houghcore import synthetic
from houghcore.detectors.engine import run
from houghcore.io.load import from_arrays
from houghcore.parameters import Parameters, all_kinds
from houghcore.pipeline import simplify
balls = synthetic.combine(synthetic.icosphere(radius=2.0), synthetic.uv_sphere(center=(5, 0, 0)))
for part, kinds in ((synthetic.bored_block().part, tuple(all_kinds())), (balls, ("sphere",))):
    mesh = from_arrays(part.vertices, part.faces)
    result = run(mesh, Parameters(kinds=kinds, max_error=0.001))
    assert result.primitives
    simplify(mesh, result.primitives, budget=result.budget)
kernels = {}
for name, module in list(sys.modules.items()):
    if name.startswith("houghcore"):
        for v in [*vars(module).values(), *getattr(module, "_KERNELS", {}).values()]:
            if isinstance(v, CPUDispatcher) and v.signatures:
                kernels[f"{v.py_func.__module__}.{v.__name__}"] = len(v.signatures)
print(len(kernels), sorted(k for k, n in kernels.items() if n > 1))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    called, twice = out.stdout.split(maxsplit=1)
    assert int(called) > 15  # the run reached the kernels
    assert twice.strip() == "[]"


def test_no_import_circle_between_houghcore_modules(import_graph):
    graph = import_graph("houghcore")
    assert "houghcore.parameters" in graph.graph["houghcore.detectors.engine"]  # the walk sees the imports
    assert graph.cycles() == []


@pytest.mark.parametrize(
    "low, high",
    [
        ("houghcore.parameters", "houghcore.detectors.engine"),  # the parameters are below the engine
        ("houghcore.detectors.protocol", "houghcore.detectors.engine"),  # the contract knows no engine
        ("houghcore.io.objsize", "houghcore.io.export"),  # the sizer and the writer share objtext
        ("houghcore.model.hybrid", "houghcore.assess.against"),  # the model measures nothing
        ("houghcore.kinds", "houghcore.model.text"),  # the kinds (and their records) are below the model
        ("houghcore.kinds", "houghcore.detectors.plane"),  # a kind reaches its detector's fit, not its detector
        ("houghcore.detectors._common.plane_fit", "houghcore.kinds"),  # the fit a kind imports builds no record
    ],
)
def test_a_lower_module_imports_no_higher_one(import_graph, low, high):
    assert high not in _reached(import_graph("houghcore").graph, low)


def _reached(graph: dict, start: str) -> set:
    """The modules ``start`` imports, directly or not (and itself)."""
    seen, todo = {start}, [start]
    while todo:
        todo += [m for m in graph[todo.pop()] if m not in seen and not seen.add(m)]
    return seen


def test_the_kinds_sit_below_the_model_and_the_detectors(import_graph):
    """The kinds and their records reach no module of the model but its frames and face areas, and
    of the detectors only the point fits a kind's refit runs (none of which builds a record)."""
    graph = import_graph("houghcore").graph
    seen = _reached(graph, "houghcore.kinds")
    assert {m for m in seen if m.startswith("houghcore.model.")} == {"houghcore.model.frames", "houghcore.model.area"}
    fits = {m for m in seen if m.startswith("houghcore.detectors.")}
    assert "houghcore.detectors.cylinder.fit" in fits  # the walk sees the refit's lazy imports
    assert not {
        m for m in fits if m.rpartition(".")[2] in ("detector", "engine", "registry", "plane", "sphere", "flat")
    }
    assert not any(
        "houghcore.kinds" in graph[m] or any(k.startswith("houghcore.kinds.") for k in graph[m]) for m in fits
    )


def test_the_cycle_check_finds_a_circle(import_graph):
    assert import_graph.cycles_of({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
