"""Rewrite docs/monty.md's generated tables from benchmarks/results/monty/protocol.json and monty_cost.json.

    python benchmarks/monty_docs.py            # after `rankorder monty benchmark ... --out benchmarks/results/monty`
                                               # and benchmarks/monty_cost.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from rankorder.monty import summary  # noqa: E402


def block(protocol: Path = ROOT / "benchmarks" / "results" / "monty" / "protocol.json") -> str:
    return summary.markdown(json.loads(protocol.read_text()))


def side_by_side(cost: Path = ROOT / "benchmarks" / "results" / "monty_cost.json") -> str:
    return summary.side_by_side(json.loads(cost.read_text()))


def replace(text: str, begin: str, end: str, new: str) -> str:
    start, stop = text.index(begin), text.index(end) + len(end)
    return text[:start] + new + text[stop:]


def main() -> int:
    docs = ROOT / "docs" / "monty.md"
    text = replace(docs.read_text(), summary.BEGIN, summary.END, block())
    docs.write_text(replace(text, summary.SIDE_BEGIN, summary.SIDE_END, side_by_side()))
    print(f"wrote {docs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
