"""The architecture's import rules, read from the source with ``ast`` (nothing under peisplan/ is imported).

* No import circle anywhere in peisplan/.
* ``peisplan/lang`` and ``peisplan/planning`` (the pure core) import nothing but themselves,
  ``peisplan/errors.py`` and the standard library; ``lang`` (the language) is below ``planning``.
* A ``peisplan plan`` or ``lint`` process imports none of the heavy libraries and none of the adapters.

What counts as a dependency. A module M depends on each module T that one of its imports reads:
``import a.b`` reads ``a.b``; ``from a.b import c`` reads the submodule ``a.b.c`` if there is one,
else the package ``a.b`` (``c`` is a name its ``__init__`` defines). Imports at module level,
inside functions and under ``if TYPE_CHECKING:`` all count, relative or absolute, and so do the
commands and benchmarks that ``peisplan.cli.app`` imports by name from its tables.

Packages, soundly. Importing ``a.b.c`` also runs the ``__init__`` of the packages ``a`` and ``a.b``,
so those are dependencies too, with two refinements that keep package ``__init__`` re-exports from
making false circles:

1. A package that is an ancestor of M itself was initialised before M ran; M importing through it
   only finds it in ``sys.modules``. So ``peisplan/__init__.py`` importing ``peisplan.lang.files``
   and ``files`` importing ``peisplan.errors`` is no circle (``peisplan`` is above ``files``), while
   ``files`` doing ``from peisplan import load_domain`` (reading the re-export, so needing the
   ``__init__`` finished) would be one, and is reported.
2. Running a package's ``__init__`` executes its module-level imports only. The edge for "importing
   ``a.b.c`` runs ``a.b/__init__``" goes to a node ``a.b:init`` whose edges are those imports; what
   the package's functions, ``TYPE_CHECKING`` block or PEP 562 ``__getattr__`` import belongs to
   ``a.b`` itself (code reading the package's names), which also depends on ``a.b:init``.

A circle is a strongly connected component of more than one node; the failure message lists each
with the imports (file:line, where they are) that close it.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from dataclasses import dataclass

from conftest import ROOT

PACKAGE = os.path.join(ROOT, "peisplan")
HEAVY = (
    "mcap",
    "pybullet",
    "numpy",
    "matplotlib",
    "zenoh",
    "rosbags",
    "hypothesis",
    "jsonschema",
    "unified_planning",
    "up_fast_downward",
    "pyperplan",
)
ADAPTERS = (
    "peisplan.execute",
    "peisplan.sim",
    "peisplan.trace",
    "peisplan.verify",
    "peisplan.fabrics",
    "peisplan.distributed",
    "peisplan.learn",
    "peisplan.interop",
)
CORE = ("peisplan.lang", "peisplan.planning")


# --------------------------------------------------------------------------- reading the imports


@dataclass(frozen=True)
class Import:
    """One import of ``source``: the module it reads, where, and whether it runs when ``source`` loads."""

    source: str
    target: str
    line: int
    deferred: bool  # inside a function, under TYPE_CHECKING or from a lazy table: not run on load
    where: str


def module_files(root: str = PACKAGE) -> dict[str, str]:
    """Dotted module name -> file, for every ``.py`` under ``root`` (a package is its ``__init__``)."""
    base = os.path.dirname(root)
    out = {}
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                parts = os.path.relpath(path, base)[:-3].split(os.sep)
                if parts[-1] == "__init__":
                    parts.pop()
                out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _import_nodes(tree: ast.Module):
    """(node, deferred, where) for every import statement, wherever it is."""
    stack = [(tree, False, "module level")]
    while stack:
        node, deferred, where = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node, deferred, where
            continue
        for child in ast.iter_child_nodes(node):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                stack.append((child, True, "in a function"))
            elif isinstance(node, ast.If) and _is_type_checking(node.test) and child in node.body:
                stack.append((child, True, "under TYPE_CHECKING"))
            else:
                stack.append((child, deferred, where))


def imports_of(name: str, path: str, modules: dict[str, str]) -> list[Import]:
    """Every import in the module ``name`` (file ``path``), resolved to the module it reads."""
    with open(path, encoding="utf-8") as handle:
        tree = ast.parse(handle.read(), path)
    is_package = os.path.basename(path) == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    out = []
    for node, deferred, where in _import_nodes(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
        out += [Import(name, t, node.lineno, deferred, where) for t in dict.fromkeys(targets)]
    return out


def lazy_table_imports() -> list[Import]:
    """The modules ``peisplan.cli.app`` imports by name: its lazy commands and its benchmarks."""
    from peisplan.cli import app

    named = [c.import_path.partition(":")[0] for c in app.ADAPTER_COMMANDS.values()]
    named += [b.module for b in app.BENCHMARKS.values()]
    return [Import("peisplan.cli.app", m, 0, True, "lazy table") for m in dict.fromkeys(named)]


def all_imports() -> tuple[dict[str, str], list[Import]]:
    modules = module_files()
    found = [i for name, path in modules.items() for i in imports_of(name, path, modules)]
    return modules, found + lazy_table_imports()


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts))]


def dependency_graph(modules: dict[str, str], found: list[Import]) -> dict[str, dict[str, Import]]:
    """Node -> {node it depends on: the import that says so}; the rules are in the module docstring."""
    packages = {m for m, p in modules.items() if os.path.basename(p) == "__init__.py"}
    graph: dict[str, dict[str, Import]] = {m: {} for m in modules}
    graph.update({f"{p}:init": {} for p in packages})
    for p in packages:
        graph[p][f"{p}:init"] = Import(p, p, 0, False, "its own __init__")

    def add(node: str, target: str, imp: Import) -> None:
        if target != node and target in graph:
            graph[node].setdefault(target, imp)

    for imp in found:
        if imp.target not in modules:
            continue
        source = imp.source
        loads = [source] + ([f"{source}:init"] if source in packages and not imp.deferred else [])
        above_source = set(_ancestors(source))
        for node in loads:
            add(node, imp.target, imp)
            for ancestor in _ancestors(imp.target):
                if ancestor not in above_source and ancestor != source:
                    add(node, f"{ancestor}:init", imp)
    return graph


def strongly_connected(graph: dict[str, dict[str, Import]]) -> list[list[str]]:
    """Tarjan's algorithm, iterative; components of more than one node, each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    out.append(sorted(component))
    return sorted(out)


def describe(component: list[str], graph: dict[str, dict[str, Import]], modules: dict[str, str]) -> str:
    """A circle and the imports that close it, one line each."""
    members = set(component)
    lines = []
    for node in component:
        for target, imp in graph[node].items():
            if target not in members or not (imp.line or imp.where == "lazy table"):
                continue
            rel = os.path.relpath(modules[imp.source], ROOT) if imp.line else "peisplan/cli/app.py"
            runs = f"  [runs {target.removesuffix(':init')}/__init__]" if target.endswith(":init") else ""
            lines.append(f"  {rel}:{imp.line} ({imp.where}) imports {imp.target}{runs}")
    return "\n".join(["circle: " + ", ".join(component), *sorted(set(lines))])


# --------------------------------------------------------------------------- the rules


def test_every_import_inside_peisplan_names_a_module_or_package():
    modules, found = all_imports()
    unresolved = sorted(
        {
            f"{os.path.relpath(modules.get(i.source, i.source), ROOT)}:{i.line} {i.target}"
            for i in found
            if i.target.split(".")[0] == "peisplan" and i.target not in modules
        }
    )
    assert not unresolved, "imports of modules that do not exist:\n" + "\n".join(unresolved)


def test_no_import_circle_in_peisplan():
    modules, found = all_imports()
    graph = dependency_graph(modules, found)
    circles = strongly_connected(graph)
    assert not circles, "\n".join(describe(c, graph, modules) for c in circles)


def _outside(found: list[Import], layer: tuple[str, ...], allowed: tuple[str, ...]) -> list[str]:
    stdlib = sys.stdlib_module_names
    bad = []
    for imp in found:
        if not imp.source.startswith(layer) or imp.where == "lazy table":
            continue
        top = imp.target.split(".")[0]
        if top in stdlib and top != "peisplan":
            continue
        if imp.target == "peisplan.errors" or imp.target.startswith(allowed):
            continue
        bad.append(f"{imp.source}:{imp.line} ({imp.where}) imports {imp.target}")
    return sorted(bad)


def test_the_core_imports_only_itself_errors_and_the_standard_library():
    _, found = all_imports()
    bad = _outside(found, tuple(c + "." for c in CORE) + CORE, tuple(c + "." for c in CORE) + CORE)
    assert not bad, "\n".join(bad)


def test_the_language_is_below_the_planners():
    _, found = all_imports()
    bad = _outside(found, ("peisplan.lang.", "peisplan.lang"), ("peisplan.lang.", "peisplan.lang"))
    assert not bad, "\n".join(bad)


def test_the_rules_see_circles_through_package_reexports(tmp_path):
    """The walker itself: a re-export read back from below is a circle, a plain submodule import is not."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .sub.a import f\n")
    (pkg / "errors.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text("from ..errors import E\n\ndef f():\n    from . import b\n")
    (pkg / "sub" / "b.py").write_text("import os\n")
    modules = module_files(str(pkg))
    found = [i for name, path in modules.items() for i in imports_of(name, path, modules)]
    assert strongly_connected(dependency_graph(modules, found)) == []
    (pkg / "sub" / "b.py").write_text("from pkg import f\n")  # reads the re-export: a real circle
    found = [i for name, path in modules.items() for i in imports_of(name, path, modules)]
    assert strongly_connected(dependency_graph(modules, found)) == [["pkg", "pkg.sub.a", "pkg.sub.b", "pkg:init"]]
    (pkg / "sub" / "b.py").write_text("import os\n")
    (pkg / "sub" / "__init__.py").write_text("from pkg import f\n")  # pkg.sub's __init__ runs first
    found = [i for name, path in modules.items() for i in imports_of(name, path, modules)]
    assert strongly_connected(dependency_graph(modules, found)) == [["pkg", "pkg.sub:init", "pkg:init"]]


# --------------------------------------------------------------------------- what a process loads

PROBE = """
import json, sys
from peisplan.cli import main
try:
    main(sys.argv[1:])
    code = 0
except SystemExit as exc:
    code = exc.code or 0
sys.stderr.write("\\nPROBE " + json.dumps({"code": code, "modules": sorted(sys.modules)}) + "\\n")
"""


def loaded_by(*args: str) -> tuple[int, list[str]]:
    """Exit status and ``sys.modules`` of a ``peisplan ARGS`` process (the console script's import path)."""
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=ROOT, capture_output=True, text=True, env=env)
    probe = json.loads(proc.stderr.rpartition("\nPROBE ")[2])
    return probe["code"], probe["modules"]


def _heavy(modules: list[str]) -> list[str]:
    return sorted(
        m
        for m in modules
        if m.split(".")[0] in HEAVY or m.startswith(tuple(a + "." for a in ADAPTERS)) or m in ADAPTERS
    )


def test_plan_imports_no_heavy_library_and_no_adapter():
    code, modules = loaded_by("plan", "scenarios/sec4.7-cross-door.toml")
    assert code == 0 and "peisplan.planning.config_planner" in modules
    assert _heavy(modules) == []


def test_plan_task_imports_no_heavy_library_and_no_adapter():
    code, modules = loaded_by("plan", "scenarios/sec6.2.3-vacuum.toml", "--task", "(cleaned bedroom)", "--parallel")
    assert code == 0 and "peisplan.planning.schedule" in modules
    assert _heavy(modules) == []


def test_lint_imports_no_heavy_library_and_no_adapter():
    code, modules = loaded_by("lint", "scenarios/sec4.7-cross-door.toml")
    assert code in (0, 1) and "peisplan.lang.lint" in modules
    assert _heavy(modules) == []
