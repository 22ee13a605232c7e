"""What a trained packet model holds: each neuron's silent share, the learned lambdas, and self-identification.

Self-identification scores every training sequence of every object against
all objects' STDP weights (summed log-likelihood over its packet pairs, the
paper's ``score``) and counts how often its own object wins, with the
per-object normalised weights the learning module uses and with the raw sums
of the paper, against chance ``1 / objects``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rankorder.algorithm import alignment
from rankorder.algorithm.scoring import log_likelihood, normalised_weights
from rankorder.monty.features import NEURONS, TAU_BASE


def identified(weights: np.ndarray, seq: np.ndarray) -> int:
    """Index of the object whose ``weights`` (C, n, n) give the sequence ``seq`` (k, n; NaN silent) the highest
    summed log-likelihood (-1 for a sequence of fewer than two packets)."""
    if len(seq) < 2:
        return -1
    return int(np.argmax(sum(log_likelihood(alignment(p, c, weights)) for p, c in zip(seq[:-1], seq[1:]))))


def packet_model(model: Path) -> dict:
    import torch

    lm = torch.load(model, weights_only=False)["lm_dict"][0]
    extra = lm.get("rankorder", {})
    names = sorted(extra.get("stdp_weights", {}))
    out: dict = {"objects": names}
    nodes = {o: np.asarray(g["patch"].get_values_for_feature("rank_times"), dtype=float)
             for o, g in lm["graph_memory"].items() if "patch" in g}
    if nodes:
        stored = np.concatenate(list(nodes.values()))
        out["silent_fraction"] = {n: float(np.mean(stored[:, i] >= TAU_BASE)) for i, n in enumerate(NEURONS)}
        out["silent_fraction_per_object"] = {o: {n: float(np.mean(t[:, i] >= TAU_BASE)) for i, n in enumerate(NEURONS)}
                                             for o, t in sorted(nodes.items())}
        out["stored_nodes"] = int(len(stored))
    if names:
        raw = np.stack([extra["stdp_weights"][o] for o in names])
        seqs = [(names.index(o), np.asarray(t, dtype=float)) for o in names for t in extra.get("sequences", {}).get(o, [])]
        seqs = [(c, t) for c, t in seqs if len(t) >= 2]
        out["lambdas"] = {o: float(extra.get("lambdas", {}).get(o, float("nan"))) for o in names}
        out["lambda_updates"] = {o: len(extra.get("lambda_history", {}).get(o, [])) for o in names}
        out["weight_norms"] = {o: float(np.linalg.norm(w)) for o, w in zip(names, raw)}
        if seqs:
            out["self_identification"] = {
                "sequences": len(seqs), "chance": 1 / len(names),
                "normalised": float(np.mean([identified(normalised_weights(raw), t) == c for c, t in seqs])),
                "raw": float(np.mean([identified(raw, t) == c for c, t in seqs])),
                "raw_winner_share": {o: float(np.mean([identified(raw, t) == i for _, t in seqs]))
                                     for i, o in enumerate(names)},
            }
    return out
