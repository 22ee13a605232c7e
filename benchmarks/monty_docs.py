"""Rewrite docs/monty.md's generated tables from benchmarks/results/monty/protocol.json.

    python benchmarks/monty_docs.py            # after `rankorder monty benchmark ... --out benchmarks/results/monty`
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


def main() -> int:
    docs = ROOT / "docs" / "monty.md"
    text = docs.read_text()
    start, end = text.index(summary.BEGIN), text.index(summary.END) + len(summary.END)
    docs.write_text(text[:start] + block() + text[end:])
    print(f"wrote {docs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
