"""Any registered prediction, one way: its data per seed, one point per seed, every value over seeds, its table."""

from __future__ import annotations

from dataclasses import asdict, fields, replace
from functools import lru_cache, partial
from pathlib import Path

import numpy as np

from rankorder import validation as check
from rankorder.experiments import methods as M
from rankorder.experiments import perturb, progress, tactile
from rankorder.experiments.common import Options, markdown_table, pyplot
from rankorder.experiments.predictions import stats
from rankorder.experiments.predictions.params import TASKS, TaskParams, check_task, radius
from rankorder.experiments.predictions.registry import PREDICTIONS, check_prediction, get


@lru_cache(maxsize=64)
def _data(prediction: str, task: str, seed: int, params: TaskParams):
    """(train, test[, seen]) traversals of one seed, the test sets perturbed; cached in memory only.

    The perturbation draws from its own stream, so a perturbed run meets the
    same sweeps as the unperturbed one (paired across perturbations too).
    """
    rng = np.random.default_rng([seed, PREDICTIONS.index(prediction), TASKS.index(task)])
    h = get(prediction)
    data = h.data(task, seed, params, rng) if task == "tactile" else h.synthetic(params, seed, rng)
    if params.perturbation == "none":
        return data
    prng = np.random.default_rng([seed, PREDICTIONS.index(prediction), TASKS.index(task),
                                  1 + list(perturb.PERTURBATIONS).index(params.perturbation)])
    return (data[0],) + tuple(perturb.perturb(d, params.perturbation, params.perturbation_size, prng)
                              for d in data[1:])


def evaluate(prediction: str, task: str, methods, seed: int, value=None, params: dict | TaskParams | None = None,
             options: Options | None = None, **backend_options) -> dict:
    """Per-method metrics of one point for one seed (JSON-ready)."""
    h = get(prediction)
    check_task(task)
    methods = M.check_methods(methods)
    seed = check.count(seed, "seed", minimum=0)
    params = (params if isinstance(params, TaskParams) else TaskParams.from_dict(params)).for_task(task)
    options = options or Options(seed=seed)
    decide = partial(M.decide, options=options, radius=radius(task), **backend_options)
    return h.evaluate(_data(prediction, task, seed, params), methods, seed, value, decide)


def summarise(prediction: str, methods, values, per_seed: dict) -> dict:
    """``per_seed[value][seed] = evaluate(...)`` -> rows of means and CIs, and what the prediction derives."""
    rows = stats.rows(methods, values, per_seed)
    return {"rows": rows, "paired": stats.paired(methods, values, per_seed),
            **get(prediction).derive(methods, values, per_seed, rows)}


def run(prediction: str, task: str, seeds: int = 10, methods=M.DEFAULT_METHODS, values=None,
        params: dict | None = None, options: Options | None = None, **backend_options) -> dict:
    h = get(prediction)
    check_task(task)
    seeds = check.count(seeds, "seeds")
    methods = M.check_methods(methods)
    values = tuple(h.values if values is None else values)
    tp = TaskParams.from_dict(params).for_task(task)
    h.check_values(values, tp)
    options = options or Options()
    per_seed: dict = {v: {} for v in values}
    packets = []
    with progress.bar(f"{prediction} {task}", len(values) * seeds, options.progress) as advance:
        for s in range(seeds):
            opts = replace(options, seed=s)
            for v in values:
                per_seed[v][s] = evaluate(prediction, task, methods, s, v, tp, opts, **backend_options)
                advance()
            packets.append(stats.packet_stats(_data(prediction, task, s, tp)[1]))
            test_sweeps = len(_data(prediction, task, s, tp)[1].labels)
    _data.cache_clear()
    ci95 = stats.ci95
    result = {"experiment": prediction, "task": task, "methods": list(methods), "seeds": seeds,
              "command": command_line(prediction, task, seeds, methods, tp, options.timing)
              if values == tuple(h.values) else None,
              "sensor": tp.sensor if task == "tactile" else None,
              "perturbation": {"name": tp.perturbation,
                               "size": perturb.check_perturbation(tp.perturbation, tp.perturbation_size)},
              "test_sweeps_per_seed": test_sweeps,
              "value_name": h.value_name, "values": list(values), "params": asdict(tp),
              "options": options.as_dict(), **summarise(prediction, methods, values, per_seed),
              "chance": 1.0 / h.n_classes(task, tp), "paper": h.paper,
              "uses": {m: M.USES[m] for m in methods},
              "packets": {"spikes_per_packet": ci95([p["spikes_per_packet"] for p in packets]),
                          "median_spikes_per_packet": float(np.median([p["median_spikes_per_packet"]
                                                                       for p in packets])),
                          "at_most_one_spike": ci95([p["at_most_one_spike"] for p in packets]),
                          "at_most_one_spike_per_class": np.mean([p["at_most_one_spike_per_class"]
                                                                  for p in packets], axis=0).tolist()}}
    if task == "tactile":
        result["objects"] = list(tactile.object_names(tp.objects))
    return result


#: task parameters the command line sets, and their flags
FLAGS = {"objects": "--objects", "train": "--train", "test": "--test", "sensor": "--sensor",
         "perturbation": "--perturbation", "perturbation_size": "--perturbation-size"}


def command_line(prediction: str, task: str, seeds: int, methods, params: TaskParams, timing: str) -> str | None:
    """The ``rankorder experiment`` command that runs this (None when a parameter has no flag)."""
    default = TaskParams()
    changed = {f.name: getattr(params, f.name) for f in fields(params)
               if getattr(params, f.name) != getattr(default, f.name)}
    if (prediction, task) == ("h3", "synthetic") and "classes" in changed:
        changed["objects"] = changed.pop("classes")
    if set(changed) - set(FLAGS):
        return None
    words = ["rankorder", "experiment", prediction, "--task", task, "--seeds", str(seeds),
             "--method", ",".join(methods)]
    words += [w for k, v in changed.items() for w in (FLAGS[k], str(v))]
    if timing != "relative":
        words += ["--timing", timing]
    return " ".join(words + ["--json"])


def table(result: dict) -> str:
    h = get(result["experiment"])
    lines = h.tables(result)
    if result.get("paired"):
        vn = result["value_name"]
        rows = [[f"`{d['a']}` - `{d['b']}`"] + ([str(d["value"])] if vn else [])
                + [stats.fmt(d), f"{d['a_better']} / {d['b_better']} / {d['ties']}"] for d in result["paired"]]
        lines.append("\nPaired over seeds (the same test sweeps), accuracy difference:\n\n" + markdown_table(
            ["pair"] + ([vn] if vn else []) + ["a - b (mean ± 95 % CI)", "seeds a better / b better / tied"], rows))
    pk = result.get("packets")
    if pk:
        lines.append(f"\nSpike packets (test contacts): {pk['spikes_per_packet']['mean']:.2f} spikes per packet; "
                     f"{100 * pk['at_most_one_spike']['mean']:.1f} % of packets have at most one spike (no order within "
                     f"the packet; two in a row pair at dt = 0, which STDP ignores); median "
                     f"{pk.get('median_spikes_per_packet', float('nan')):g} spikes.\n")
    where = f"task `{result['task']}`" + (f", sensor `{result['sensor']}`" if result.get("sensor") else "")
    pt = result.get("perturbation") or {"name": "none"}
    if pt["name"] != "none":
        where += f", perturbation `{pt['name']}` (size {pt['size']:g}) on test sweeps"
    lines.append(f"\nPaper: {h.paper_line(result)}. "
                 f"Mean ± 95 % CI (t) over {result['seeds']} seeds; {where}; chance "
                 f"{100 * result['chance']:.1f} %. Methods read: "
                 + "; ".join(f"`{m}` {result['uses'][m]}" for m in result["methods"]) + ".\n")
    return "".join(lines)


def figure(result: dict, path: Path) -> None:
    plt = pyplot()
    fig = get(result["experiment"]).figure(result, plt)
    fig.savefig(path, format="png", dpi=110)
    plt.close(fig)
