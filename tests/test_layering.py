"""No import inside a function hides a cycle: with every import of a rankorder module hoisted to the top of
its file, the modules still form an acyclic graph (lazy imports are only for start-up time or optional
dependencies)."""

import ast
from pathlib import Path

import rankorder

ROOT = Path(rankorder.__file__).parent


def _modules() -> dict[str, Path]:
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = ("rankorder", *f.relative_to(ROOT).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts))]


def import_graph() -> dict[str, set[str]]:
    """Module -> the rankorder modules (and, for a submodule, the packages it runs) that any of its imports
    executes, wherever in the file the import stands; a module's own packages are left out."""
    mods = _modules()

    def resolve(name: str) -> str:
        while name not in mods:
            name = name.rpartition(".")[0]
        return name

    graph = {}
    for m, f in mods.items():
        targets = set()
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                targets |= {resolve(a.name) for a in node.names if a.name.startswith("rankorder.")}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("rankorder"):
                for a in node.names:
                    full = f"{node.module}.{a.name}"
                    targets.add(full if full in mods else resolve(node.module))
        own = set(_ancestors(m)) | {m}
        graph[m] = {t for target in targets for t in (target, *_ancestors(target)) if t not in own and t in mods}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The graph's strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while not comp or comp[-1] != v:
                comp.append(stack.pop())
                on.discard(comp[-1])
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_even_with_function_level_imports_hoisted():
    assert cycles(import_graph()) == []


def test_the_check_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
