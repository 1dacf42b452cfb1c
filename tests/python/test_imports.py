"""The package's import graph, read from the source (AST, every module under src/deltaquad,
imports inside functions included): no library module imports a study, a study imports no
private name of the library, and no import cycle exists. No extension needed (cheap)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src"
PKG = "deltaquad"
#: Compiled extension modules (no source file): leaves of the graph.
EXTENSIONS = {"deltaquad._core", "deltaquad._plant"}
#: Modules that may import the studies: the command line, which runs them, and
#: ``deltaquad run``'s dispatcher (a planar mission's figure is the 6.2 study's).
FRONT_ENDS = {"deltaquad.cli", "deltaquad.run"}


def _modules() -> dict[str, Path]:
    mods = {}
    for f in sorted((SRC / PKG).rglob("*.py")):
        parts = list(f.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        mods[".".join(parts)] = f
    return mods


def _imports(name: str, path: Path, known: set[str]) -> list[tuple[str, str | None]]:
    """(target module, imported name or None) of every import statement of module ``name``."""
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, None) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.append((sub, None) if sub in known else (mod, a.name))
    return [(t, n) for t, n in out if t == PKG or t.startswith(PKG + ".")]


def _graph() -> tuple[dict[str, set[str]], dict[str, list[tuple[str, str | None]]]]:
    mods = _modules()
    known = set(mods) | EXTENSIONS
    raw = {m: _imports(m, p, known) for m, p in mods.items()}
    graph = {m: {t for t, _ in imps if t != m} for m, imps in raw.items()}
    return graph, raw


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component with more than one module (Tarjan), sorted."""
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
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
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(comps)


def test_cycle_finder_finds_a_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert _cycles(g) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_graph_sees_the_studies():
    graph, _ = _graph()
    assert "deltaquad.studies.reproduce" in graph
    assert "deltaquad.studies.reproduce" in graph["deltaquad.cli"]
    assert "deltaquad.sim.runner" in graph["deltaquad.studies.stabilisation.runs"]  # lazy import, inside a function


def test_library_imports_no_study():
    graph, _ = _graph()
    bad = {m: sorted(t for t in ts if t.startswith("deltaquad.studies"))
           for m, ts in graph.items()
           if not m.startswith("deltaquad.studies") and m not in FRONT_ENDS}
    assert {m: ts for m, ts in bad.items() if ts} == {}


def test_studies_use_public_names_only():
    _, raw = _graph()
    bad = [(m, t, n) for m, imps in raw.items() if m.startswith("deltaquad.studies")
           for t, n in imps if not t.startswith("deltaquad.studies")
           and (any(p.startswith("_") for p in t.split(".")) or (n or "").startswith("_"))]
    assert bad == []


def test_no_import_cycle():
    graph, _ = _graph()
    assert _cycles(graph) == []


def _outside_main_blocks(tree: ast.Module):
    """Every node of ``tree`` except those under ``if __name__ == "__main__":`` (a script's entry)."""
    def is_main(n):
        return (isinstance(n, ast.If) and isinstance(n.test, ast.Compare) and isinstance(n.test.left, ast.Name)
                and n.test.left.id == "__name__")
    stack = [tree]
    while stack:
        n = stack.pop()
        yield n
        stack.extend(c for c in ast.iter_child_nodes(n) if not is_main(c))


def test_only_the_cli_chooses_the_matplotlib_backend():
    """Importing any module leaves the backend alone; the CLI (and a script's main block) picks Agg."""
    calls = []
    for m, path in _modules().items():
        for node in _outside_main_blocks(ast.parse(path.read_text(), str(path))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "use"
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "matplotlib"):
                calls.append(m)
    assert calls == ["deltaquad.cli"]
