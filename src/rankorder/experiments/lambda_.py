"""Experiment 3 (paper Table 4): convergence of the learnable lambda.

Each object is a closed loop of contacts (the sensor circles it), so the
contact stream repeats the object's pattern and every transition, the
wrap-around included, is a real pair of consecutive contacts. The three
object models are trained with STDP on such loops. Then, for each object,
300 contacts are explored; at every contact the accumulator scores the
transition against all three models, and ``adapt_lambda`` is driven by the
paper's prediction error ``1 - exp(log_lik[best])`` computed on that contact.
No per-object constant enters the prediction error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rankorder.algorithm import AdaptiveEvidenceAccumulator, ExplorationStep, TemporalClassifier
from rankorder import validation as check
from rankorder.experiments import paper, progress
from rankorder.experiments.common import Options, markdown_table, pyplot
from rankorder.synthetic import CONTACT_PERIOD, LAMBDA_OBJECTS, add_noise, onsets

NAME = "lambda"
KEYS = ("uniform", "moderate", "complex")
LAPS = 3  # training loops: 3 laps -> 9 contacts, 8 transitions


def loop_features(obj, contacts: int) -> np.ndarray:
    f = obj.features()
    return f[np.arange(contacts) % len(f)]


def run(options: Options, steps: int = 300, sigma: float = 0.05, alpha: float = 0.001,
        initial_lambda: float = 0.5, tail: int = 50) -> dict:
    alpha = check.in_range(alpha, "alpha", 0.0, 1.0)
    initial_lambda = check.in_range(initial_lambda, "initial_lambda", 0.0, 1.0)
    steps = check.count(steps, "steps", minimum=2)
    tail = check.count(tail, "tail")
    if tail > steps:
        raise check.RankorderError(f"tail must be <= steps ({steps}), got {tail}")
    rng = np.random.default_rng(options.seed)
    k = LAPS * 3
    train_x = np.concatenate([add_noise(np.broadcast_to(loop_features(o, k), (options.train, k, 3)), sigma,
                                        options.noise_model, rng) for o in LAMBDA_OBJECTS])
    train_y = np.repeat(np.arange(len(LAMBDA_OBJECTS)), options.train)
    weights = TemporalClassifier(timing=options.timing).fit(train_x, train_y, onsets(k)).weights_
    curves, pe_mean, correct = {}, {}, {}
    with progress.bar("lambda steps", steps * len(LAMBDA_OBJECTS), options.progress) as advance:
        for c, (key, obj) in enumerate(zip(KEYS, LAMBDA_OBJECTS)):
            acc = AdaptiveEvidenceAccumulator(len(LAMBDA_OBJECTS), initial_lambda=initial_lambda, alpha=alpha)
            explorer = ExplorationStep(weights, accumulator=acc, timing=options.timing)
            xs = add_noise(loop_features(obj, steps), sigma, options.noise_model, rng)
            lam, pes, best = [], [], []
            for t in range(steps):
                out = explorer.step(xs[t], onset=t * CONTACT_PERIOD)
                lam.append(float(acc.lambdas[c]))
                if out["prediction_error"] is not None:
                    pes.append(out["prediction_error"])
                    best.append(out["best"])
                advance()
            curves[key] = lam
            pe_mean[key] = float(np.mean(pes))
            correct[key] = float(np.mean(np.asarray(best) == c))
    return {
        "experiment": NAME, "options": options.as_dict(),
        "params": {"steps": steps, "sigma": sigma, "alpha": alpha, "initial_lambda": initial_lambda, "tail": tail},
        "lambdas": {k: float(np.mean(v[-tail:])) for k, v in curves.items()},
        "mean_prediction_error": pe_mean,
        "best_is_true_object": correct,
        "max_reachable_change": alpha * 0.5 * steps,
        "curves": curves,
        "paper": paper.LAMBDA,
    }


def table(result: dict) -> str:
    p = result["params"]
    rows = [[key, LAMBDA_OBJECTS[i].contacts, f"{result['lambdas'][key]:.3f}", f"{paper.LAMBDA[key]:.2f}",
             f"{result['mean_prediction_error'][key]:.3f}", f"{100 * result['best_is_true_object'][key]:.1f} %"]
            for i, key in enumerate(KEYS)]
    lo, hi = p["initial_lambda"] - result["max_reachable_change"], p["initial_lambda"] + result["max_reachable_change"]
    return markdown_table(["Object", "Contacts", "lambda (ours)", "lambda (paper)", "mean prediction error",
                           "best = true object"], rows) + (
        f"\nMean over the last {p['tail']} of {p['steps']} steps; alpha = {p['alpha']}, initial lambda "
        f"{p['initial_lambda']}, sigma = {p['sigma']}. With |0.5 - PE| <= 0.5 per step, lambda can only reach "
        f"[{max(lo, 0):.3f}, {min(hi, 1):.3f}] in {p['steps']} steps.\n")


def figure(result: dict, path: Path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.8))
    for i, key in enumerate(KEYS):
        ax.plot(result["curves"][key], color=f"C{i}", label=f"{key} (ours)")
        ax.axhline(paper.LAMBDA[key], color=f"C{i}", ls="--", alpha=0.6, label=f"{key} (paper)")
    ax.set_xlabel("step (contact)")
    ax.set_ylabel("lambda")
    ax.set_ylim(0, 1)
    ax.set_title(f"Learned lambda, alpha = {result['params']['alpha']}")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)
