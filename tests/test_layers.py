"""The dependency picture of issue 13 holds, import by import (module top and function bodies).

::

    base (errors, limits, files, json_memo, progress, expression_parser, equations)
      → design → materials → symbolic → model ─┬→ perturbation (generic MMS engine)
                                               └→ numeric      (generic periodic / QP engine)
      → analysis (a design meets both engines) → reports (formats) / study → cli

A module may import from its own layer or a lower one. The two engines never import each
other. The one way up is a result's ``.plot()`` delegating to ``reports.plotting`` with an
import inside the function (issue 13, "Plotting"). Nothing but the CLI imports the CLI.
The graph is read with :mod:`ast` from the sources, so an import hidden in a function counts.
"""
from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "motorlink"

#: layer rank of each top-level module or subpackage of motorlink
RANK = {
    "<root>": 0, "__version__": 0, "errors": 0, "limits": 0, "files": 0, "json_memo": 0, "progress": 0,
    "expression_parser": 0, "equations": 0,
    "design": 1, "materials": 2, "symbolic": 3, "model": 4,
    "perturbation": 5, "numeric": 5,
    "analysis": 6, "reports": 7, "study": 7, "cli": 8, "__main__": 9,
}
ENGINES = {"perturbation", "numeric"}


def _module_name(path: Path) -> tuple[str, str]:
    """(dotted module name, the package its relative imports start from)."""
    rel = path.relative_to(SRC.parent).with_suffix("")
    name = ".".join(rel.parts)
    if name.endswith(".__init__"):
        name = name[: -len(".__init__")]
        return name, name
    return name, name.rsplit(".", 1)[0]


def _layer(dotted: str) -> str:
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else "<root>"


def _imports(path: Path):
    """(target module, line, inside a function) for every motorlink import in ``path``."""
    name, package = _module_name(path)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[: len(base) - (child.level - 1)]
                    mod = ".".join(base + ([child.module] if child.module else []))
                else:
                    mod = child.module or ""
                if mod == "motorlink":
                    found.extend((f"motorlink.{a.name}", child.lineno, in_function) for a in child.names)
                elif mod.startswith("motorlink."):
                    found.append((mod, child.lineno, in_function))
            elif isinstance(child, ast.Import):
                found.extend((a.name, child.lineno, in_function) for a in child.names
                             if a.name.startswith("motorlink."))
            visit(child, inner)

    visit(tree, False)
    return name, found


@functools.lru_cache(maxsize=1)
def _all_imports() -> tuple:
    out = []
    for path in sorted(SRC.rglob("*.py")):
        name, found = _imports(path)
        out += [(name, path, target, line, in_function) for target, line, in_function in found]
    return tuple(out)


def test_every_module_has_a_layer():
    layers = {_layer(_module_name(p)[0]) for p in SRC.rglob("*.py")}
    assert layers <= set(RANK), f"modules without a layer in RANK: {sorted(layers - set(RANK))}"


def test_the_graph_is_read():
    """The reader finds the imports it must (a test that could not fail would prove nothing)."""
    edges = {(_layer(n), _layer(t)) for n, _, t, _, _ in _all_imports()}
    assert ("analysis", "numeric") in edges and ("analysis", "perturbation") in edges
    assert ("cli", "analysis") in edges and ("model", "symbolic") in edges


@pytest.mark.parametrize("engine, other", [("numeric", "perturbation"), ("perturbation", "numeric")])
def test_the_engines_do_not_import_each_other(engine, other):
    bad = [f"{p.relative_to(SRC)}:{line} imports {t}" for n, p, t, line, _ in _all_imports()
           if _layer(n) == engine and _layer(t) == other]
    assert not bad, "\n".join(bad)


def test_imports_point_down_the_picture():
    bad = []
    for name, path, target, line, in_function in _all_imports():
        src, dst = _layer(name), _layer(target)
        if src == dst or RANK[dst] < RANK[src]:
            continue
        if RANK[dst] == RANK[src] == 0:
            continue  # the base modules (errors, limits, parser ...) use each other
        engines_crossed = {src, dst} <= ENGINES
        if target.startswith("motorlink.reports.plotting") and in_function and not engines_crossed:
            continue  # a result's .plot() delegates to reports/plotting (issue 13)
        bad.append(f"{path.relative_to(SRC)}:{line} ({src}) imports {target} ({dst})"
                   + (" inside a function" if in_function else " at module top"))
    assert not bad, "imports pointing up the layer picture:\n" + "\n".join(bad)


def test_only_the_cli_imports_the_cli():
    bad = [f"{p.relative_to(SRC)}:{line} imports {t}" for n, p, t, line, _ in _all_imports()
           if _layer(t) == "cli" and _layer(n) not in ("cli", "__main__")]
    assert not bad, "\n".join(bad)
