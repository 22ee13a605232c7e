"""Experiment 2 (paper Table 3): traversal discrimination across sensor noise levels."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rankorder import validation as check
from rankorder.experiments import paper, progress, traversal
from rankorder.experiments.common import Options, markdown_table, pct, pyplot

NAME = "noise"
SIGMAS = tuple(s for s, _, _ in paper.NOISE)


def run(options: Options, sigmas: tuple[float, ...] = SIGMAS, repeats: int = 5, **backend_options) -> dict:
    """Each level is run ``repeats`` times on fresh training and test sets; rows hold the means.

    One training set of 50 traversals per object makes the learned weights
    noisy at large sigma (single runs spread by about +-6 points at
    sigma = 0.5), so the table reports the mean and its 95 % interval.
    """
    repeats = check.count(repeats, "repeats")
    rows = []
    keys = ("temporal_accuracy", "pipeline_accuracy", "dense_accuracy", "ordered_dense_accuracy",
            "transition_accuracy", "transition_normalised_accuracy", "agreement_with_algorithm")
    with progress.bar("noise levels", len(sigmas) * repeats, options.progress) as advance:
        for level, sigma in enumerate(sigmas):
            runs = []
            for rep in range(repeats):
                rng = np.random.default_rng([options.seed, level, rep])  # each run reproducible on its own
                runs.append(traversal.evaluate(options, sigma, rng, **backend_options))
                advance()
            row = {"sigma": sigma}
            for key in keys:
                if key in runs[0]:
                    vals = np.array([r[key] for r in runs])
                    row[key] = float(vals.mean())
                    row[key + "_runs"] = vals.tolist()
            row["temporal_ci95"] = ci95(row["temporal_accuracy_runs"], 2 * options.trials)
            rows.append(row)
    return {"experiment": NAME, "options": options.as_dict(), "repeats": repeats, "rows": rows,
            "paper": [{"sigma": s, "temporal_accuracy": t, "dense_accuracy": d} for s, t, d in paper.NOISE]}


def ci95(runs: list[float], n_test: int) -> float:
    """Half-width of the 95 % interval of the mean: between-run spread, or binomial error for one run."""
    runs = np.asarray(runs, dtype=float)
    if runs.size > 1:
        return float(1.96 * runs.std(ddof=1) / np.sqrt(runs.size))
    p = runs[0]
    return float(1.96 * np.sqrt(max(p * (1 - p), 1.0 / n_test) / n_test))


def _paper_row(sigma: float) -> tuple[float | None, float | None]:
    for s, t, d in paper.NOISE:
        if abs(s - sigma) < 1e-12:
            return t, d
    return None, None


def table(result: dict) -> str:
    rows = []
    for r in result["rows"]:
        pt, pd = _paper_row(r["sigma"])
        rows.append([f"{r['sigma']:.2f}", pct(r["dense_accuracy"]), pct(pd), pct(r["ordered_dense_accuracy"]),
                     pct(r["transition_accuracy"]), pct(r["transition_normalised_accuracy"]), f"{pct(r['temporal_accuracy'])} ± {100 * r['temporal_ci95']:.1f}",
                     pct(r["pipeline_accuracy"]), pct(pt),
                     f"{100 * (r['temporal_accuracy'] - r['dense_accuracy']):+.1f} pp"]
                    + ([pct(r["agreement_with_algorithm"])] if "agreement_with_algorithm" in r else []))
    header = ["sigma", "Dense (ours)", "Dense (paper)", "Ordered dense (ours)", "Transition (ours)",
              "Transition, normalised (ours)",
              "Temporal (ours, 95 % CI)", "Pipeline (ours)", "Temporal (paper)", "Gap (ours)"]
    if result["rows"] and "agreement_with_algorithm" in result["rows"][0]:
        header.append("Agreement with algorithm")
    o = result["options"]
    return markdown_table(header, rows) + (
        f"\nMean of {result['repeats']} runs per level, each with {o['train']} training and {o['trials']} test "
        f"traversals per object; seed {o['seed']}, "
        f"backend `{o['backend']}`, timing `{o['timing']}`, noise `{o['noise_model']}`, "
        f"onset jitter {o.get('onset_jitter', 0.0)}.\n")


def figure(result: dict, path: Path) -> None:
    plt = pyplot()
    s = [r["sigma"] for r in result["rows"]]
    fig, ax = plt.subplots(figsize=(6, 3.8))
    ax.errorbar(s, [r["temporal_accuracy"] for r in result["rows"]], yerr=[r["temporal_ci95"] for r in result["rows"]],
                fmt="o-", color="C0", capsize=3, label="temporal (ours)")
    ax.plot(s, [r["dense_accuracy"] for r in result["rows"]], "s-", color="C1", label="dense (ours)")
    ax.plot(s, [r["ordered_dense_accuracy"] for r in result["rows"]], "^-", color="C2", label="ordered dense (ours)")
    ax.plot(s, [r["transition_accuracy"] for r in result["rows"]], "D-", color="C3", label="transition (ours)")
    ax.plot(s, [r["transition_normalised_accuracy"] for r in result["rows"]], "d--", color="C5",
            label="transition, normalised (ours)")
    ax.plot(s, [r["pipeline_accuracy"] for r in result["rows"]], "v-", color="C4", label="pipeline (ours)")
    ax.plot([p["sigma"] for p in result["paper"]], [p["temporal_accuracy"] for p in result["paper"]], "o--",
            color="C0", alpha=0.5, label="temporal (paper)")
    ax.plot([p["sigma"] for p in result["paper"]], [p["dense_accuracy"] for p in result["paper"]], "s--",
            color="C1", alpha=0.5, label="dense (paper)")
    ax.axhline(0.5, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("feature noise sigma")
    ax.set_ylabel("accuracy")
    ax.set_ylim(0.3, 1.05)
    ax.set_title("Accuracy vs sensor noise")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)
