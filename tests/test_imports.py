"""The package's import graph has no circle, and the numbers modules import no plotting.

The graph is read from the source by :mod:`ast`, one node per module under
``tceas_ctrl/`` (a package is its ``__init__``), one edge per ``import``
statement of the package's own modules, at module level or inside a function
(a lazy import still closes a circle the first time it runs):

* relative imports are resolved against the importing module's package;
* ``import a.b`` is an edge to ``a.b``;
* ``from a import name`` is an edge to the submodule ``a.name`` when that is
  a module, else to ``a`` (its ``__init__``); when ``a``'s ``__init__``
  imports its names on first use (PEP 562, a module-level dict literal
  ``_ORIGIN = {name: relative module}``), the edge goes to the module that
  ``_ORIGIN`` names, which is what ``__getattr__`` then imports.

Re-exports: importing ``a.b.c`` runs ``a/__init__`` and ``a/b/__init__``
first, and a package's ``__init__`` imports its submodules to re-export
their names. Counting those implicit parent imports would make every
re-exporting package a circle with each of its submodules, so they are not
edges: a submodule has an edge to its own parent's ``__init__`` only when it
really imports a name defined there (``from . import name``, with ``name``
not a submodule). The edges from an ``__init__`` to the submodules it
re-exports are ordinary edges.
"""

import ast
import json
import pathlib
import subprocess
import sys

import tceas_ctrl

ROOT = pathlib.Path(tceas_ctrl.__file__).parent


def _modules():
    """``{dotted name: (path, is package)}`` of every module of the package."""
    found = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        package = parts[-1] == "__init__"
        found[".".join(parts[:-1] if package else parts)] = (path, package)
    return found


def _absolute(package, level, module):
    """The absolute name of ``from <level dots><module> import ...`` in `package`."""
    if not level:
        return module
    base = package.split(".")[:len(package.split(".")) - level + 1]
    return ".".join(base + ([module] if module else []))


def _lazy_origins(modules):
    """``{package: {name: absolute module}}`` of the PEP 562 packages' ``_ORIGIN`` tables."""
    origins = {}
    for name, (path, package) in modules.items():
        if not package:
            continue
        for node in ast.parse(path.read_text()).body:
            if (isinstance(node, ast.Assign) and len(node.targets) == 1
                    and getattr(node.targets[0], "id", None) == "_ORIGIN"):
                table = ast.literal_eval(node.value)
                origins[name] = {k: _absolute(name, len(v) - len(v.lstrip(".")), v.lstrip("."))
                                 for k, v in table.items()}
    return origins


def import_graph():
    """``{module: {imported module: first line}}`` over the package's own modules."""
    modules = _modules()
    origins = _lazy_origins(modules)
    graph = {}
    for name, (path, package) in modules.items():
        here = name if package else name.rpartition(".")[0]
        edges = graph[name] = {}
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _absolute(here, node.level, node.module)
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    targets.append(sub if sub in modules
                                   else origins.get(base, {}).get(alias.name, base))
            for target in targets:
                if target in modules and target != name:
                    edges.setdefault(target, node.lineno)
    return graph


def find_cycle(graph):
    """One circle of `graph` as ``[a, b, ..., a]``, or None (depth-first search)."""
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        state[node] = "done"
        stack.pop()
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_graph_is_read_as_documented():
    graph = import_graph()
    # a function-level import, a relative one through a lazy package, a module-level one
    assert "tceas_ctrl.reproduction.runner" in graph["tceas_ctrl.cli"]
    assert "tceas_ctrl.reproduction.analysis" in graph["tceas_ctrl.reproduction.figures"]
    assert "tceas_ctrl.jit" in graph["tceas_ctrl.jit_loop"]          # from . import jit
    assert "tceas_ctrl.linear.margins" in graph["tceas_ctrl.linear"]   # a re-export
    assert "tceas_ctrl" in graph["tceas_ctrl.reproduction.runner"]     # from .. import __version__
    assert find_cycle({"a": {"b": 1}, "b": {"c": 1}, "c": {"a": 1}}) == ["a", "b", "c", "a"]


def test_no_import_circle():
    graph = import_graph()
    cycle = find_cycle(graph)
    assert cycle is None, "import circle: " + " -> ".join(
        f"{a} (line {graph[a][b]})" for a, b in zip(cycle, cycle[1:])) + f" -> {cycle[-1]}"


def test_the_reproduction_numbers_import_no_matplotlib():
    done = subprocess.run(
        [sys.executable, "-c", "import json, sys; import tceas_ctrl.reproduction.analysis; "
         "print(json.dumps([m for m in ('matplotlib', 'tceas_ctrl.reproduction.figures') "
         "if m in sys.modules]))"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == []


def test_the_studies_are_attributes_of_the_package():
    import tceas_ctrl as tc
    assert tc.linear.frozen_point and tc.digital.run_study and tc.campaign.run_campaign
    assert tc.reproduction.reproduce
    assert {"linear", "digital", "campaign", "reproduction"} <= set(dir(tc))
