"""The packages' layers: README.md's table of rows, where a package imports only from the rows below its own,
holds for every import of every module, wherever in its file the import stands; and no import inside a function
hides a cycle (with every import of a rankorder module hoisted to the top of its file, the modules still form an
acyclic graph: lazy imports are only for start-up time or optional dependencies)."""

import ast
import re
from pathlib import Path

import rankorder

ROOT = Path(rankorder.__file__).parent
README = ROOT.parents[1] / "README.md"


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


def layers(text: str) -> dict[str, int]:
    """Package -> its row in the table under README's "### Layers" heading (``| row | `a`, `b` | ... |``)."""
    section = text.split("### Layers", 1)[1].split("\n#", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 2 and cells[0].isdigit():
            for name in re.findall(r"`(\w+)`", cells[1]):
                assert name not in rows, f"{name} stands on two rows of the table"
                rows[name] = int(cells[0])
    return rows


def package_of(module: str) -> str:
    """``rankorder.a.b`` -> ``a``: the package (or top-level module) a module belongs to."""
    return module.split(".")[1]


def upward_imports(graph: dict[str, set[str]], rows: dict[str, int]) -> dict[tuple[str, str], list[str]]:
    """(importing package, imported package) -> the modules' imports that do not go to a lower row."""
    out: dict[tuple[str, str], list[str]] = {}
    for module, targets in graph.items():
        if module == "rankorder":
            continue
        for target in targets:
            a, b = package_of(module), package_of(target)
            if a != b and rows[b] >= rows[a]:
                out.setdefault((a, b), []).append(f"{module} -> {target}")
    return out


def test_every_package_stands_on_one_row_of_the_table():
    packages = {package_of(m) for m in import_graph() if m != "rankorder"}
    assert set(layers(README.read_text())) == packages


def test_no_package_imports_upward_or_across_its_row():
    found = upward_imports(import_graph(), layers(README.read_text()))
    assert {pair: sorted(mods) for pair, mods in found.items()} == {}


def test_the_check_finds_an_upward_import_and_one_across_a_row():
    rows = {"model": 3, "algorithm": 3, "backends": 5}
    graph = {"rankorder.model.a": {"rankorder.backends.numpy"}, "rankorder.backends.numpy": {"rankorder.model.a"},
             "rankorder.algorithm.b": {"rankorder.model.a"}}
    assert upward_imports(graph, rows) == {("model", "backends"): ["rankorder.model.a -> rankorder.backends.numpy"],
                                           ("algorithm", "model"): ["rankorder.algorithm.b -> rankorder.model.a"]}


def test_the_table_is_read_from_readme():
    rows = layers(README.read_text())
    assert rows["errors"] == 0 and rows["model"] == rows["algorithm"] < rows["backends"] < rows["cli"]


def test_no_import_cycle_even_with_function_level_imports_hoisted():
    assert cycles(import_graph()) == []


def test_the_check_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
