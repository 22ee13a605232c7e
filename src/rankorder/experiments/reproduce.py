"""``rankorder reproduce``: the paper's three experiments and one REPORT.md."""

from __future__ import annotations

from pathlib import Path

from rankorder import io
from rankorder.experiments import lambda_, noise, traversal
from rankorder.experiments.common import Options, write_outputs

SECTIONS = (
    (traversal, "Experiment 1: traversal discrimination (paper Section 6, Prediction 3)"),
    (noise, "Experiment 2: noise robustness (paper Table 3)"),
    (lambda_, "Experiment 3: lambda convergence (paper Table 4)"),
)


def run(out: str | Path, seed: int = 0, progress: bool = False) -> Path:
    out = Path(out)
    options = Options(seed=seed, progress=progress)
    parts = ["# rankorder: reproduction of Bose (2026)\n",
             "Our numbers beside the paper's. How each experiment is read, and why our numbers differ where "
             "they do, is in `docs/results.md`.\n"]
    for module, title in SECTIONS:
        result = module.run(options)
        write_outputs(out, module.NAME, result, module.table(result), lambda p, m=module, r=result: m.figure(r, p))
        parts += [f"\n## {title}\n", module.table(result), f"\n![{module.NAME}]({module.NAME}/{module.NAME}.png)\n"]
    return io.write_text(out / "REPORT.md", "".join(parts))
