"""The layer contract of the library, over its import graph (every ``import hoplib...`` in every module,
at module level or inside a function): no import cycle among modules, nothing but the command line imports
the file steps (``hoplib.steps``; the workflow scripts call them), the validation studies import neither the
multi-start portfolio nor the tour planner,
and no module reaches down to a later layer (the layers of ``src/hoplib/README.md``); and no module outside
the benchmarks is longer than 600 lines (a numba kernel module: 800)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "hoplib"

#: the layers, first to last: a module may import its own layer and those before it.  A package or
#: module name stands for everything under it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("hoplib.config", "hoplib.io", "hoplib.data"),
    ("hoplib.models.body",),
    ("hoplib.models.geometry", "hoplib.models.index_cache", "hoplib.models.gravity.polyhedron",
     "hoplib.models.gravity.sh"),
    ("hoplib.models.gravity.grid",),
    ("hoplib.dynamics",),
    ("hoplib.warmstart",),
    ("hoplib.scp",),
    ("hoplib.mission",),
    ("hoplib.studies", "hoplib.multistart", "hoplib.tour"),
    ("hoplib.steps",),
    ("hoplib.report",),
    ("hoplib.bench", "hoplib.cli", "hoplib.api", "hoplib"),
)
#: the modules of the library that may call the file steps
STEP_CALLERS = ("hoplib.steps", "hoplib.cli")
#: (importer, imported) pairs the contract forbids beyond the layer order
FORBIDDEN = (("hoplib.studies", "hoplib.multistart"), ("hoplib.studies", "hoplib.tour"))
#: the most lines a module may have (the benchmarks aside), and a numba kernel module
MAX_MODULE_LINES = 600
MAX_KERNEL_MODULE_LINES = 800


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The module of the library that ``name`` (a module or a name inside one) lives in."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def import_graph() -> dict[str, set[str]]:
    """Module -> the library modules it imports (``from a.b import c`` counts a.b.c when it is a module)."""
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for mod, path in modules.items():
        pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        out: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    base = ".".join(anchor + ([base] if base else []))
                names = [f"{base}.{a.name}" for a in node.names] + [base]
            for n in names:
                if n.split(".")[0] == "hoplib":
                    target = _resolve(n, modules)
                    if target and target != mod:
                        out.add(target)
        graph[mod] = out
    return graph


def _layer(mod: str) -> int:
    best, depth = None, -1
    for i, layer in enumerate(LAYERS):
        for prefix in layer:
            if (mod == prefix or mod.startswith(prefix + ".")) and prefix.count(".") > depth:
                best, depth = i, prefix.count(".")
    if best is None:
        raise AssertionError(f"{mod} is in no layer of the contract: add it to LAYERS")
    return best


def _under(mod: str, prefix: str) -> bool:
    return mod == prefix or mod.startswith(prefix + ".")


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph()


def test_no_import_cycle(graph):
    assert _cycles(graph) == []


def test_nothing_imports_the_file_steps(graph):
    """Only the front doors call the file steps: the workflow scripts (not modules of the library) and the
    command line."""
    bad = sorted((m, t) for m, ts in graph.items() for t in ts
                 if _under(t, "hoplib.steps") and not any(_under(m, p) for p in STEP_CALLERS))
    assert bad == []


def test_studies_import_neither_multistart_nor_tour(graph):
    bad = sorted((m, t) for m, ts in graph.items() for t in ts for a, b in FORBIDDEN
                 if _under(m, a) and _under(t, b))
    assert bad == []


def test_no_module_imports_a_later_layer(graph):
    bad = sorted((m, t) for m, ts in graph.items() for t in ts
                 if m != "hoplib" and _layer(t) > _layer(m))
    assert bad == []


def test_no_private_name_crosses_modules():
    """``from hoplib.x import _name`` nowhere in the library or its tests: a name another module needs is
    public (the issue's rule: shared kernels are public)."""
    bad = []
    for path in sorted([*PACKAGE.rglob("*.py"), *(SRC.parent / "tests").rglob("*.py")]):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("hoplib"):
                bad += [f"{path.name}: {node.module}.{a.name}" for a in node.names
                        if a.name.startswith("_") and not a.name.startswith("__")]
    assert bad == []


def _is_kernel_module(tree: ast.Module) -> bool:
    """A numba kernel module: it imports numba or decorates a function with ``njit``."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "numba" for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "numba":
            return True
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for dec in node.decorator_list:
                target = dec.func if isinstance(dec, ast.Call) else dec
                name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
                if name == "njit":
                    return True
    return False


def test_no_module_is_too_long():
    """No module outside ``hoplib.bench`` exceeds MAX_MODULE_LINES lines; a numba kernel module may reach
    MAX_KERNEL_MODULE_LINES."""
    bad = []
    for mod, path in _modules().items():
        if _under(mod, "hoplib.bench"):
            continue
        text = path.read_text()
        lines = len(text.splitlines())
        limit = MAX_KERNEL_MODULE_LINES if _is_kernel_module(ast.parse(text, str(path))) else MAX_MODULE_LINES
        if lines > limit:
            bad.append(f"{mod}: {lines} lines (at most {limit})")
    assert bad == []


#: the redesign's own rule for functions outside the numba kernels and the benchmarks
MAX_FUNCTION_LINES = 80
MAX_PUBLIC_PARAMETERS = 8


def _is_kernel(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """A numba kernel: decorated with ``njit`` or ``jit``."""
    for dec in fn.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


def test_no_function_is_too_long_or_takes_too_many_parameters():
    """No function outside the numba kernels and ``hoplib.bench`` is longer than MAX_FUNCTION_LINES
    lines, and no public one (a name without a leading underscore) takes more than
    MAX_PUBLIC_PARAMETERS parameters (self and cls not counted; *args and **kwargs counted)."""
    bad = []
    for mod, path in _modules().items():
        if _under(mod, "hoplib.bench"):
            continue
        for fn in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)) or _is_kernel(fn):
                continue
            n_lines = fn.end_lineno - fn.lineno + 1
            a = fn.args
            params = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs if x.arg not in ("self", "cls")]
            params += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
            if n_lines > MAX_FUNCTION_LINES:
                bad.append(f"{mod}.{fn.name}: {n_lines} lines")
            if not fn.name.startswith("_") and len(params) > MAX_PUBLIC_PARAMETERS:
                bad.append(f"{mod}.{fn.name}: {len(params)} parameters")
    assert bad == []
