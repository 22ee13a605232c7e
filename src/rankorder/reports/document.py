"""A report as a list of blocks, rendered twice: Markdown (figures by relative path) and self-contained HTML.

Blocks are tuples: ``("h", level, text)``, ``("p", text)``, ``("table", header, rows)``,
``("img", relative path, alt)``, ``("md", markdown)``. :func:`write` writes
``REPORT.md`` and ``report.html``: the HTML is that Markdown rendered by
markdown-it-py (CommonMark with GitHub's pipe tables, raw HTML escaped), its
figures embedded as base64 PNG. Number formatting (:func:`num`, :func:`pj`,
:func:`pct`) lives here too.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any
from urllib.parse import unquote

import numpy as np
from markdown_it import MarkdownIt

from rankorder import io

FIG_DIR = "figures"


# ---------------------------------------------------------------- numbers

def num(x: float | int | None, digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    if isinstance(x, (int, np.integer)) or float(x).is_integer() and abs(x) < 1e15:
        return f"{int(x):,}".replace(",", " ")
    if abs(x) >= 100:
        return f"{x:,.1f}".replace(",", " ")
    return f"{x:.{digits}g}"


def pj(x: float | None) -> str:
    """An energy in pJ with a readable unit."""
    if x is None:
        return "-"
    for unit, scale in (("J", 1e12), ("mJ", 1e9), ("uJ", 1e6), ("nJ", 1e3)):
        if abs(x) >= scale:
            return f"{x / scale:.3g} {unit}"
    return f"{x:.3g} pJ"


def pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


# ---------------------------------------------------------------- blocks

def h(level, text):
    return ("h", level, text)


def p(text):
    return ("p", text)


def table(header, rows):
    return ("table", header, rows)


def img(name, alt):
    return ("img", name, alt)


def md(text):
    return ("md", text)


# ---------------------------------------------------------------- rendering

def to_markdown(blocks: list) -> str:
    parts = []
    for b in blocks:
        if b[0] == "h":
            parts.append("#" * b[1] + " " + b[2] + "\n")
        elif b[0] == "p":
            parts.append(b[1] + "\n")
        elif b[0] == "md":
            parts.append(b[1].rstrip() + "\n")
        elif b[0] == "img":
            parts.append(f"![{b[2]}]({b[1]})\n")
        elif b[0] == "table":
            header, rows = b[1], b[2]
            lines = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
            lines += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
            parts.append("\n".join(lines) + "\n")
    return "\n".join(parts)


def _cell(x: Any) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
         "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}"
         "td,th{border:1px solid #ccc;padding:3px 6px;text-align:left;vertical-align:top}"
         "th{background:#f3f3f3}img{max-width:100%}code{background:#f5f5f5;padding:0 2px}")


def _markdown_renderer(base: Path) -> MarkdownIt:
    """CommonMark with pipe tables and without raw HTML; each image's file (relative to ``base``) embedded."""
    renderer = MarkdownIt("commonmark", {"html": False}).enable("table")

    def embedded_image(self, tokens, idx, options, env):
        token = tokens[idx]
        data = base64.b64encode((base / unquote(token.attrGet("src"))).read_bytes()).decode("ascii")
        token.attrSet("src", f"data:image/png;base64,{data}")
        return self.image(tokens, idx, options, env)

    renderer.add_render_rule("image", embedded_image)
    return renderer


def to_html(blocks: list, base: Path, title: str) -> str:
    """The report's Markdown (:func:`to_markdown`) as one self-contained HTML page."""
    body = _markdown_renderer(base).render(to_markdown(blocks))
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{STYLE}</style></head><body>\n{body}</body></html>\n")


def write(out: Path, blocks: list, title: str) -> tuple[Path, Path]:
    out.mkdir(parents=True, exist_ok=True)
    md = io.write_text(out / "REPORT.md", to_markdown(blocks))
    page = io.write_text(out / "report.html", to_html(blocks, out, title))
    return md, page
