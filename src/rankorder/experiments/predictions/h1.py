"""H1: accuracy at k = 2 .. 10 contacts, and contacts until the true object's evidence reaches 0.9."""

from __future__ import annotations

import numpy as np

from rankorder import validation as check
from rankorder.experiments.common import markdown_table
from rankorder.experiments.predictions.base import Curve
from rankorder.experiments.predictions.stats import accuracy, confusion, fmt

CONFIDENCE = 0.9


class H1(Curve):
    name = "h1"
    values = (2, 4, 6, 8, 10)
    value_name = "k"
    xlabel = "contacts k"
    paper = "temporal reaches the dense baseline's 8-contact accuracy at 5-6 contacts"

    def check_values(self, values, params) -> None:
        if max(values) > params.contacts:
            raise check.RankorderError(f"k must be <= contacts ({params.contacts}), got {max(values)}")

    def evaluate(self, data, methods, seed, value, decide) -> dict:
        train, test = data[0], data[1]
        k = check.count(int(value), "k", minimum=2)
        tr, te = train.take(k), test.take(k)
        cache: dict = {}
        out = {}
        for m in methods:
            d = decide(m, tr, te, evidence=m in ("temporal", "temporal-normalised", "pipeline", "dense"), cache=cache)
            res = {"accuracy": accuracy(te.labels, d["pred"]),
                   "per_class": [float(np.mean(d["pred"][te.labels == c] == c)) for c in np.unique(te.labels)],
                   "confusion": confusion(te.labels, d["pred"], int(te.labels.max()) + 1)}
            if "evidence" in d:
                ev = d["evidence"][np.arange(len(te.labels)), :, te.labels]        # (T, k-1) true-class evidence
                reached = ev >= CONFIDENCE
                first = np.where(reached.any(1), reached.argmax(1) + 2, 0)          # contacts (2nd contact = step 1)
                res["reached_90"] = float(np.mean(first > 0))
                res["contacts_to_90"] = float(first[first > 0].mean()) if np.any(first > 0) else None
                res["final_true_evidence"] = float(ev[:, -1].mean())
            out[m] = res
        return out

    def derive(self, methods, values, per_seed, rows) -> dict:
        acc = {m: [r[m]["accuracy"]["mean"] for r in rows] for m in methods}
        ks = list(values)
        derived = {}
        if "dense" in methods and 8 in ks:
            target = acc["dense"][ks.index(8)]
            derived["dense_accuracy_at_8"] = target
            for m in methods:
                hit = [k for k, a in zip(ks, acc[m]) if a >= target]
                derived[f"{m}_contacts_to_dense_at_8"] = hit[0] if hit else None
        return {"derived": derived}

    def tables(self, result: dict) -> list[str]:
        methods = result["methods"]
        lines = super().tables(result)
        last = result["rows"][-1]
        ev = [m for m in methods if "reached_90" in last[m]]
        if ev:
            rows = [[m, fmt(last[m]["reached_90"]), fmt(last[m]["contacts_to_90"], percent=False),
                     fmt(last[m]["final_true_evidence"], percent=False)] for m in ev]
            lines.append(f"\nAccumulator confidence (lambda = 0.5) at k = {last['value']}:\n\n" + markdown_table(
                ["method", "sweeps reaching 0.9", "contacts to 0.9 (those reaching)", "final true-class evidence"],
                rows))
        d = result.get("derived", {})
        if "dense_accuracy_at_8" in d:
            rows = [[m, str(d.get(f"{m}_contacts_to_dense_at_8") or "not reached")] for m in methods]
            lines.append(f"\nContacts needed to reach dense's 8-contact accuracy ({100 * d['dense_accuracy_at_8']:.1f} %)"
                         f" - paper: temporal at 5-6:\n\n" + markdown_table(["method", "contacts (ours)"], rows))
        pk = result.get("packets")
        if result.get("objects"):
            show = [m for m in methods if "per_class" in last[m]]
            share = {m: np.asarray(last[m]["confusion"]).sum(0) / max(np.asarray(last[m]["confusion"]).sum(), 1)
                     for m in show}
            rows = [[o] + [f"{100 * last[m]['per_class'][i]:.1f} % ({100 * share[m][i]:.0f} %)" for m in show]
                    + ([f"{100 * pk['at_most_one_spike_per_class'][i]:.0f} %"] if pk else [])
                    for i, o in enumerate(result["objects"])]
            lines.append(f"\nPer object at k = {last['value']}: accuracy (share of all decisions naming the object):\n\n"
                         + markdown_table(["object"] + [f"{m} (ours)" for m in show]
                                          + (["packets of <= 1 spike"] if pk else []), rows))
        return lines
