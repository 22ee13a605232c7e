"""H2: Gaussian noise on every coordinate estimate at inference (k = 6); the slope and the crossover sigma."""

from __future__ import annotations

import numpy as np

from rankorder import validation as check
from rankorder.experiments import methods as M
from rankorder.experiments import tasks
from rankorder.experiments.common import markdown_table
from rankorder.experiments.predictions.base import Curve
from rankorder.experiments.predictions.stats import accuracy, ci95, fmt

H2_K = 6


class H2(Curve):
    name = "h2"
    values = (0.0, 0.5, 1.0, 2.0, 5.0)
    value_name = "sigma"
    xlabel = "coordinate noise sigma (world units)"
    paper = ("temporal degrades more slowly as sigma grows, up to a crossover sigma where the velocity "
             "assumption fails; beyond it both degrade at the same rate")

    def evaluate(self, data, methods, seed, value, decide) -> dict:
        train, test = data[0], data[1]
        sigma = check.in_range(value, "sigma", 0.0, np.inf, hi_open=True)
        k = min(H2_K, train.k)
        noise_rng = np.random.default_rng([seed, 2, int(round(sigma * 1000))])
        tr, te = train.take(k), tasks.coordinate_noise(test.take(k), sigma, noise_rng)
        cache: dict = {}
        out: dict = {m: {"accuracy": accuracy(te.labels, decide(m, tr, te, cache=cache)["pred"])} for m in methods}
        true = te.locations - te.locations[:, :1]
        out["diagnostics"] = {  # mean error of each contact's displacement from the first, world units
            "latency_displacement_error": float(np.linalg.norm(
                (M.latency_displacement(te) - true)[:, 1:, :2], axis=-1).mean()),
            "coordinate_displacement_error": float(np.linalg.norm(
                (M.coordinate_displacement(te) - true)[:, 1:], axis=-1).mean())}
        return out

    def derive(self, methods, values, per_seed, rows) -> dict:
        sig = np.asarray(values, dtype=float)
        out: dict = {"slopes": {m: ci95([np.polyfit(sig, [per_seed[v][s][m]["accuracy"] for v in values], 1)[0]
                                         for s in per_seed[values[0]]]) for m in methods}}
        if "monty" in methods and "latency" in methods:
            # paired over seeds: latency - monty; the crossover is the smallest sigma whose 95 % CI is above 0
            diffs = []
            for v in values:
                d = ci95([per_seed[v][s]["latency"]["accuracy"] - per_seed[v][s]["monty"]["accuracy"]
                          for s in per_seed[v]])
                d["value"] = v
                diffs.append(d)
            out["latency_minus_monty"] = diffs
            cross = [d["value"] for d in diffs if d["ci95"] is not None and d["mean"] - d["ci95"] > 0]
            out["crossover_sigma"] = float(cross[0]) if cross else None
        return out

    def extra_columns(self, result: dict):
        if "diagnostics" not in result["rows"][0]:
            return [], []
        return (["coordinate displacement error", "timing displacement error (x-y)"],
                [lambda r: fmt(r["diagnostics"]["coordinate_displacement_error"], percent=False),
                 lambda r: fmt(r["diagnostics"]["latency_displacement_error"], percent=False)])

    def tables(self, result: dict) -> list[str]:
        lines = super().tables(result)
        rows = [[m, fmt(result["slopes"][m], percent=False)] for m in result["methods"]]
        lines.append("\nDegradation slope (accuracy per world unit of sigma, least squares per seed):\n\n"
                     + markdown_table(["method", "slope (ours)"], rows))
        if "crossover_sigma" in result:
            c = result["crossover_sigma"]
            rows = [[str(d["value"]), fmt(d)] for d in result["latency_minus_monty"]]
            lines.append("\nTiming-decoded vs sensed displacement, `latency` - `monty` (paired over seeds):\n\n"
                         + markdown_table(["sigma", "difference (ours)"], rows)
                         + f"\nCrossover sigma (smallest sigma whose 95 % CI of `latency` - `monty` is above 0): "
                         f"{'none in range' if c is None else c}.\n")
        return lines
