"""Experiment 1 (paper Section 6, Prediction 3): S-C-E vs E-C-S traversal discrimination."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rankorder.algorithm import (DenseBaseline, NormalisedTransitionBaseline, OrderedDenseBaseline, PipelineClassifier,
                                 TransitionBaseline)
from rankorder.experiments import paper
from rankorder.experiments.classify import temporal_decisions
from rankorder.experiments.common import Options, markdown_table, pct, pyplot
from rankorder.synthetic import TRAVERSAL_OBJECTS, dataset, onsets
from rankorder.traversal import TraversalParams, jittered_onsets

NAME = "traversal"
#: methods beside the temporal classifier, in table order
BASELINES = ("pipeline", "dense", "ordered_dense", "transition", "transition_normalised")
#: shortest interval a jittered draw may take (the network's limit is 2 K - 1 = 21 steps, docs/network.md)
MIN_INTERVAL = 0.025


def contact_onsets(options: Options, n: int, k: int, rng: np.random.Generator) -> np.ndarray | None:
    """Per-traversal onsets (n, k), or None for the network's regular contact period.

    ``options.contact_interval`` (default: that period) is the interval, or with
    ``options.onset_jitter > 0`` the median interval; a jittered draw is at
    least ``MIN_INTERVAL``, a fixed interval is taken as given (the network
    refuses one it cannot pair).
    """
    if options.onset_jitter == 0 and options.contact_interval is None:
        return None
    period = TraversalParams(1, 1).contact_period if options.contact_interval is None else options.contact_interval
    if options.onset_jitter == 0:
        return jittered_onsets((n, k), period, 0.0, rng)
    return jittered_onsets((n, k), period, options.onset_jitter, rng, MIN_INTERVAL)


def evaluate(options: Options, sigma: float, rng: np.random.Generator, **backend_options) -> dict:
    """Train and test every classifier at one noise level (and onset jitter)."""
    train_x, train_y = dataset(TRAVERSAL_OBJECTS, sigma, options.train, rng, options.noise_model)
    test_x, test_y = dataset(TRAVERSAL_OBJECTS, sigma, options.trials, rng, options.noise_model)
    on = onsets(train_x.shape[1])
    train_on = contact_onsets(options, len(train_y), train_x.shape[1], rng)
    test_on = contact_onsets(options, len(test_y), test_x.shape[1], rng)
    temporal = temporal_decisions(options, train_x, train_y, test_x, on, train_onsets=train_on,
                                  test_onsets=test_on, **backend_options)
    pipe = PipelineClassifier().fit(train_x, train_y, on if train_on is None else train_on)
    preds = {
        "temporal": temporal["pred"],
        "pipeline": pipe.predict(test_x, on if test_on is None else test_on),
        "dense": DenseBaseline().fit(train_x, train_y).predict(test_x),
        "ordered_dense": OrderedDenseBaseline().fit(train_x, train_y).predict(test_x),
        "transition": TransitionBaseline().fit(train_x, train_y).predict(test_x),
        "transition_normalised": NormalisedTransitionBaseline().fit(train_x, train_y).predict(test_x),
    }
    out = {f"{k}_accuracy": float(np.mean(p == test_y)) for k, p in preds.items()}
    out["per_object"] = {o.name: {k: float(np.mean(p[test_y == c] == c)) for k, p in preds.items()}
                         for c, o in enumerate(TRAVERSAL_OBJECTS)}
    if "agreement_with_algorithm" in temporal:
        out["agreement_with_algorithm"] = temporal["agreement_with_algorithm"]
    out["_weights"] = temporal.get("weights")
    out["_trained"] = temporal.get("trained")
    if "result" in temporal:  # a network run: what its run directory records
        out["_run"] = {"test": temporal["result"], "training": temporal["training"], "labels": test_y,
                       "settings": temporal["settings"]}
    return out


def run(options: Options, sigma: float = 0.05, **backend_options) -> dict:
    rng = np.random.default_rng(options.seed)
    r = evaluate(options, sigma, rng, **backend_options)
    weights = r.pop("_weights")
    trained = r.pop("_trained")
    run_parts = r.pop("_run", None)
    result = {"experiment": NAME, "options": options.as_dict(), "sigma": sigma, **r, "paper": paper.TRAVERSAL}
    if weights is not None:
        result["weights"] = np.asarray(weights).tolist()
    if trained is not None:
        result["_trained_network"] = trained  # written as network.json by write_outputs, not into JSON
    if run_parts is not None:
        result["_run"] = run_parts  # spikes, training runs and labels for the run directory, not into JSON
    return result


def table(result: dict) -> str:
    p = paper.TRAVERSAL
    rows = [[name, pct(v["dense"]), pct(p["per_object"][name]["dense"]), pct(v["ordered_dense"]), pct(v["transition"]),
             pct(v["transition_normalised"]), pct(v["temporal"]), pct(v["pipeline"]),
             pct(p["per_object"][name]["temporal"])]
            for name, v in result["per_object"].items()]
    rows.append(["Overall", pct(result["dense_accuracy"]), pct(p["dense_accuracy"]),
                 pct(result["ordered_dense_accuracy"]), pct(result["transition_accuracy"]),
                 pct(result["transition_normalised_accuracy"]),
                 pct(result["temporal_accuracy"]), pct(result["pipeline_accuracy"]), pct(p["temporal_accuracy"])])
    t = markdown_table(["Object", "Dense (ours)", "Dense (paper)", "Ordered dense (ours)", "Transition (ours)",
                        "Transition, normalised (ours)", "Temporal (ours)", "Pipeline (ours)", "Temporal (paper)"],
                       rows)
    o = result["options"]
    note = (f"\nsigma = {result['sigma']}, {o['train']} training and {o['trials']} test traversals per object, "
            f"seed {o['seed']}, backend `{o['backend']}`, timing `{o['timing']}`, noise `{o['noise_model']}`, "
            f"onset jitter {o.get('onset_jitter', 0.0)}"
            f"{'' if o.get('contact_interval') is None else ', contact interval %g s' % o['contact_interval']}. "
            "Dense sums are identical for both objects, so the dense baseline is at chance by construction; "
            "the ordered-dense baseline (contacts concatenated in order) and the transition baseline (sum of "
            "x_t outer x_t+1, also on L2-normalised contacts) are the fair order-aware comparisons. Pipeline: all four components (packets, "
            "LatencyDecoder, STDP alignment, adaptive accumulator) on the host.\n")
    if "agreement_with_algorithm" in result:
        note += f"\nAgreement of the network's decisions with the algorithm's: {pct(result['agreement_with_algorithm'])}.\n"
    return t + note


def figure(result: dict, path: Path) -> None:
    plt = pyplot()
    names = list(result["per_object"]) + ["Overall"]
    ours_t = [result["per_object"][n]["temporal"] for n in names[:-1]] + [result["temporal_accuracy"]]
    ours_d = [result["per_object"][n]["dense"] for n in names[:-1]] + [result["dense_accuracy"]]
    ours_o = [result["per_object"][n]["ordered_dense"] for n in names[:-1]] + [result["ordered_dense_accuracy"]]
    ours_p = [result["per_object"][n]["pipeline"] for n in names[:-1]] + [result["pipeline_accuracy"]]
    ours_x = [result["per_object"][n]["transition"] for n in names[:-1]] + [result["transition_accuracy"]]
    ours_xn = ([result["per_object"][n]["transition_normalised"] for n in names[:-1]]
               + [result["transition_normalised_accuracy"]])
    p = paper.TRAVERSAL
    pap_t = [p["per_object"][n]["temporal"] for n in names[:-1]] + [p["temporal_accuracy"]]
    pap_d = [p["per_object"][n]["dense"] for n in names[:-1]] + [p["dense_accuracy"]]
    x = np.arange(len(names))
    fig, ax = plt.subplots(1, 2 if "weights" in result else 1, figsize=(11 if "weights" in result else 6, 3.6),
                           squeeze=False)
    a = ax[0, 0]
    w = 0.1
    bars = [(ours_t, "temporal (ours)", "", "C0"), (pap_t, "temporal (paper)", "//", "C0"),
            (ours_p, "pipeline (ours)", "", "C4"), (ours_d, "dense (ours)", "", "C1"),
            (pap_d, "dense (paper)", "//", "C1"), (ours_o, "ordered dense (ours)", "", "C2"),
            (ours_x, "transition (ours)", "", "C3"), (ours_xn, "transition, normalised (ours)", "", "C5")]
    for i, (vals, label, hatch, color) in enumerate(bars):
        a.bar(x + (i - (len(bars) - 1) / 2) * w, vals, w, label=label, hatch=hatch, color=color,
              alpha=0.6 if hatch else 1.0)
    a.axhline(0.5, color="grey", lw=0.8, ls=":")
    a.set_xticks(x, names)
    a.set_ylim(0, 1.05)
    a.set_ylabel("accuracy")
    a.set_title(f"Traversal discrimination, sigma = {result['sigma']}")
    a.legend(fontsize=7, loc="lower right")
    if "weights" in result:
        W = np.asarray(result["weights"])
        b = ax[0, 1]
        lim = np.abs(W).max() or 1.0
        b.imshow(np.concatenate([W[0], np.full((W.shape[1], 1), np.nan), W[1]], axis=1), cmap="RdBu_r",
                 vmin=-lim, vmax=lim)
        b.set_title("learned W: A (left), B (right); rows pre S,C,E")
        b.set_xticks([])
        b.set_yticks(range(W.shape[1]), ["N_smooth", "N_curved", "N_edge"][: W.shape[1]])
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)
