"""A bundle's one-file scripts, made of rankorder's modules: a module's code written in place of the line that
imports it, so the script needs no rankorder installed and runs the very code rankorder itself runs.

Each module written in this way uses the standard library (and, for lava_graph.py, numpy and lava-nc) only, and
its code below its docstring stands alone (no ``from __future__`` import, which must open a file).
"""

from __future__ import annotations

import ast
from pathlib import Path


def code_of(path: str | Path) -> str:
    """The source of the module at ``path`` below its docstring, without the blank lines around it."""
    text = Path(path).read_text(encoding="utf-8")
    tree = ast.parse(text)
    start = tree.body[0].end_lineno if ast.get_docstring(tree) is not None else 0
    return "".join(text.splitlines(keepends=True)[start:]).strip("\n")


def inline(text: str, line: str, path: str | Path) -> str:
    """``text`` with its one line ``line`` (an import of the module at ``path``) replaced by that module's code
    (code_of)."""
    if not line.endswith("\n") or text.count(line) != 1:
        raise AssertionError(f"the text must hold the line {line.strip()!r} once")
    return text.replace(line, code_of(path) + "\n")
