"""The protocol's numbers from its tasks' records: statistics that fit a paired design, the table, the figure.

Every arm is evaluated on the same episodes (object x rotation x seed), so an
arm is compared with stock episode by episode, and with its parent (the arm its
one change is made on) likewise: an exact McNemar test on the discordant pairs,
and the accuracy difference with a 95 % bootstrap interval resampling objects
(the unit the result should generalise over). Seeds share
nothing but the protocol, so they are pooled, not treated as replicates.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rankorder.monty import stats, verdicts

CONTACTS = 8   # the paper's H1: dense Monty's accuracy after 8 contacts


def paired(eps: list[dict], base: list[dict]) -> dict:
    """An arm against another on their common episodes: exact McNemar, the accuracy difference and its 95 %
    interval resampling objects."""
    pa, pb = stats.paired(eps, base)
    return {**stats.mcnemar([e["correct"] for e in pa], [e["correct"] for e in pb]), "episodes": len(pa),
            "difference": stats.accuracy(pa) - stats.accuracy(pb),
            "difference_ci95_objects": stats.bootstrap(pa, pb, lambda x, y: stats.accuracy(x) - stats.accuracy(y))}


def arm_summary(eps: list[dict], base: list[dict], cpu_s: float, max_steps: int, target: float) -> dict:
    acc_curve = stats.curve(eps, max_steps)
    ends = {}
    for e in eps:
        ends[e["result"]] = ends.get(e["result"], 0) + 1
    terminal = [e["matching_steps"] for e in eps if e["result"] in ("correct", "confused")]
    rot = [e["rotation_error_deg"] for e in eps if e["correct"] and e["rotation_error_deg"] is not None]
    seeds = sorted({e["seed"] for e in eps})
    return {
        "accuracy": stats.accuracy(eps), "episodes": len(eps),
        "accuracy_per_seed": {str(s): stats.accuracy([e for e in eps if e["seed"] == s]) for s in seeds},
        "paired_vs_stock": paired(eps, base),
        "rotation_error_deg": {"median": float(np.median(rot)) if rot else None,
                               "mean": float(np.mean(rot)) if rot else None, "episodes": len(rot)},
        "matching_steps": float(np.mean([e["matching_steps"] for e in eps])),
        "monty_steps": float(np.mean([e["monty_steps"] for e in eps])),
        "steps_to_terminal": {"mean": float(np.mean(terminal)) if terminal else None,
                              "fraction_terminal": len(terminal) / len(eps)},
        "cpu_s_per_episode": cpu_s / len(eps),
        "cpu_ms_per_monty_step": 1000 * cpu_s / max(1, sum(e["monty_steps"] for e in eps)),
        "goal_states": {"attempted": sum(e["goals_attempted"] for e in eps),
                        "achieved": sum(e.get("goals_achieved", 0) for e in eps)},
        "results": dict(sorted(ends.items())),
        "accuracy_vs_matching_steps": acc_curve,
        "steps_to_stock_at_contacts": stats.steps_to(acc_curve, target),
        "steps_to_stock_at_contacts_ci95_objects": stats.bootstrap(
            eps, base, lambda x, y: stats.steps_to(stats.curve(x, max_steps), stats.curve(y, max_steps)[CONTACTS])),
    }


def summarise(spec: dict, todo: list[dict], records: dict[str, dict | None]) -> dict:
    """The protocol's result from the tasks' records; a task without a record (not run yet) is left out, and
    ``complete`` says whether any was."""
    from rankorder.monty.run import ARMS

    groups: dict[tuple[str, str], list[dict]] = {}
    cpu: dict[tuple[str, str], float] = {}
    training = {}
    for t in todo:
        r = records.get(t["dir"])
        if r is None:
            continue
        if t["kind"] == "train":
            training[t["training"]] = {"cpu_s": r["cpu_s"], "wall_s": r["wall_s"],
                                       "episodes": len(t["objects"]) * len(t["rotations"])}
            continue
        k = (t["group"], t["arm"])
        groups.setdefault(k, []).extend(r["episodes"])
        cpu[k] = cpu.get(k, 0.0) + r["cpu_s"]
    max_steps = max((e["matching_steps"] for eps in groups.values() for e in eps), default=0)
    base = groups.get(("protocol", "stock"), [])
    target = stats.curve(base, max_steps)[min(CONTACTS, max_steps)] if base else None
    arms = {a: arm_summary(groups[("protocol", a)], base, cpu[("protocol", a)], max_steps, target)
            for a in spec["arms"] if groups.get(("protocol", a)) and base}
    for a, summ in arms.items():  # the ablation: each arm against the arm its one change is made on
        parent = ARMS[a].parent
        if parent is not None and groups.get(("protocol", parent)):
            pv = paired(groups[("protocol", a)], groups[("protocol", parent)])
            pv["parent_only"] = pv.pop("stock_only")
            summ["paired_vs_parent"] = {"parent": parent, **pv}
    sweep = []
    for level in spec["noise_levels"]:
        group = "protocol" if level == spec["noise_standard"] else f"noise{level}"
        base0 = [e for e in groups.get((group, "stock"), []) if e["seed"] == 0]
        row = {}
        for a in spec["arms"]:
            eps = [e for e in groups.get((group, a), []) if e["seed"] == 0]
            if eps and base0:
                pa, pb = stats.paired(eps, base0)
                row[a] = {"accuracy": stats.accuracy(eps), "episodes": len(eps),
                          "paired_vs_stock": stats.mcnemar([e["correct"] for e in pa], [e["correct"] for e in pb])}
        if row:
            sweep.append({"location_noise_m": level, "seed": 0, "arms": row})
    pose = groups.get(("training_pose", "stock"), [])
    out = {
        "protocol": "10distinctobj", "complete": all(records.get(t["dir"]) is not None for t in todo),
        "tasks": {"total": len(todo), "done": sum(records.get(t["dir"]) is not None for t in todo)},
        "spec": spec, "objects": spec["objects"], "training": training,
        "training_pose": {"stock": {"accuracy": stats.accuracy(pose), "episodes": len(pose)}} if pose else {},
        "contacts": CONTACTS, "stock_accuracy_at_contacts": target,
        "arms": arms, "changes": {a: {"parent": ARMS[a].parent, "change": ARMS[a].change} for a in spec["arms"]},
        "noise_sweep": sweep,
        "episodes": {f"{g}/{a}": [{k: v for k, v in e.items() if k not in ("mlh", "_right")} for e in eps]
                     for (g, a), eps in sorted(groups.items())},
    }
    out["verdicts"] = verdicts.judge(out, groups, max_steps)
    return out


def _pct(x):
    return "n/a" if x is None else f"{100 * x:.1f}"


def _ci(pair):
    lo, hi = pair
    return "n/a" if lo is None else f"[{100 * lo:+.1f}, {100 * hi:+.1f}]"


def table(result: dict) -> str:
    s = result["spec"]
    rows = [f"{len(result['objects'])} objects ({', '.join(result['objects'])}); training: {s['train_rotations']} of "
            f"Monty's rotations, {s['exploration_steps']} exploration steps per episode, no noise; evaluation: "
            f"{s['eval_rotations']} random rotations x {s['seeds']} seed(s), Monty's standard noise, at most "
            f"{s['max_eval_steps']} matching steps.", ""]
    pose = result["training_pose"].get("stock")
    if pose:
        rows += [f"Training-pose check (stock at the training rotations, no noise): {_pct(pose['accuracy'])} % of "
                 f"{pose['episodes']} episodes (floor 90 %).", ""]
    if not result["arms"]:
        return "\n".join(rows + ["No evaluation has finished yet."]) + "\n"
    rows += ["| arm | change on its parent | accuracy % | episodes | - stock (points) | 95 % CI, objects | "
             "McNemar p (arm-only / stock-only) | rotation error deg (median) | matching steps | "
             "steps to terminal (share) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name, a in result["arms"].items():
        ch = result["changes"][name]
        change = "-" if ch["parent"] is None else f"{ch['parent']} + {ch['change']}"
        pv = a["paired_vs_stock"]
        rot = a["rotation_error_deg"]["median"]
        term = a["steps_to_terminal"]
        term_mean = "n/a" if term["mean"] is None else f"{term['mean']:.1f}"
        rows.append(f"| {name} | {change} | {_pct(a['accuracy'])} | {a['episodes']} | {100 * pv['difference']:+.1f} | "
                    f"{_ci(pv['difference_ci95_objects'])} | {pv['p']:.3g} ({pv['arm_only']} / {pv['stock_only']}) | "
                    f"{'n/a' if rot is None else f'{rot:.1f}'} | {a['matching_steps']:.1f} | "
                    f"{term_mean} ({100 * term['fraction_terminal']:.0f} %) |")
    ablation = [(n, a["paired_vs_parent"]) for n, a in result["arms"].items() if "paired_vs_parent" in a]
    if ablation:
        rows += ["", "One change at a time: each arm against its parent, on the same episodes.", "",
                 "| arm | its one change | parent | - parent (points) | 95 % CI, objects | "
                 "McNemar p (arm-only / parent-only) |", "|---|---|---|---|---|---|"]
        rows += [f"| {n} | {result['changes'][n]['change']} | {pv['parent']} | {100 * pv['difference']:+.1f} | "
                 f"{_ci(pv['difference_ci95_objects'])} | {pv['p']:.3g} ({pv['arm_only']} / {pv['parent_only']}) |"
                 for n, pv in ablation]
    rows += ["", f"| arm | matching steps to stock's accuracy after {result['contacts']} "
             f"({_pct(result['stock_accuracy_at_contacts'])} %) | 95 % CI, objects |", "|---|---|---|"]
    for name, a in result["arms"].items():
        lo, hi = a["steps_to_stock_at_contacts_ci95_objects"]
        reach = a["steps_to_stock_at_contacts"]
        rows.append(f"| {name} | {'never' if reach is None else reach} | "
                    f"{'n/a' if lo is None else f'[{lo:.0f}, {hi:.0f}]'} |")
    names = list(result["arms"])
    rows += ["", "| location noise (m, seed 0) | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for level in result["noise_sweep"]:
        cells = [level["arms"].get(n) for n in names]
        rows.append(f"| {level['location_noise_m']} | " + " | ".join(
            "not run" if c is None else f"{_pct(c['accuracy'])} (p {c['paired_vs_stock']['p']:.2g})" for c in cells) + " |")
    return "\n".join(rows) + "\n"


def cost_table(result: dict) -> str:
    """CPU per evaluation episode of every arm against stock's (the set-up of each chunk included), split into
    episode length (Monty steps) and CPU per Monty step, and the trainings' CPU."""
    rows = ["| arm | CPU s per episode | / stock | Monty steps per episode | CPU ms per Monty step | / stock |",
            "|---|---|---|---|---|---|"]
    stock = result["arms"].get("stock", {})
    for n, a in result["arms"].items():
        per_step = a.get("cpu_ms_per_monty_step")
        rows.append(f"| {n} | {a['cpu_s_per_episode']:.1f} | "
                    f"{a['cpu_s_per_episode'] / stock.get('cpu_s_per_episode', float('nan')):.2f} | "
                    f"{a['monty_steps']:.0f} | " + ("n/a | n/a |" if per_step is None else
                                                    f"{per_step:.1f} | {per_step / stock['cpu_ms_per_monty_step']:.2f} |"))
    rows += ["", "Training CPU s: " + ", ".join(f"{k} {v['cpu_s']:.0f} ({v['episodes']} episodes)"
                                                  for k, v in result["training"].items()) + "."]
    return "\n".join(rows) + "\n"


def figure(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    for name, a in result["arms"].items():
        c = a["accuracy_vs_matching_steps"]
        ax1.plot(range(len(c)), c, label=name)
    ax1.axhline(1 / len(result["objects"]), color="grey", ls=":", label="chance")
    ax1.axvline(result["contacts"], color="grey", ls="--", lw=0.8)
    ax1.set_xlabel("matching steps")
    ax1.set_ylabel("accuracy (most likely object)")
    ax1.set_ylim(0, 1.02)
    if result["arms"]:
        ax1.legend(fontsize=8, ncol=2, loc="lower right")  # below the curves, above chance
    for name in result["arms"]:
        pts = [(lv["location_noise_m"] * 1000, lv["arms"][name]["accuracy"]) for lv in result["noise_sweep"]
               if name in lv["arms"]]
        ax2.plot([x for x, _ in pts], [y for _, y in pts], marker="o", label=name)
    ax2.set_xlabel("location noise (mm), seed 0")
    ax2.set_ylabel("accuracy at episode end")
    ax2.set_ylim(0, 1.02)
    if result["arms"]:
        ax2.legend(fontsize=8)
    fig.suptitle(f"Monty's 10distinctobj protocol on {len(result['objects'])} objects")
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=120)
    plt.close(fig)


def model_table(model: dict) -> str:
    """The packet model's neurons (silent share in stored nodes), lambdas and self-identification."""
    if not model or "silent_fraction" not in model:
        return "No packet model.\n"
    rows = ["| neuron | " + " | ".join(model["silent_fraction"]) + " |", "|---" * (len(model["silent_fraction"]) + 1) + "|",
            "| silent in stored nodes % | " + " | ".join(f"{100 * v:.0f}" for v in model["silent_fraction"].values())
            + " |", "", f"{model['stored_nodes']} stored nodes over {len(model['objects'])} objects.", ""]
    if "lambdas" in model:
        rows += ["| object | learned lambda | lambda updates | STDP weight norm |", "|---|---|---|---|"]
        rows += [f"| {o} | {model['lambdas'][o]:.3f} | {model['lambda_updates'][o]} | {model['weight_norms'][o]:.3f} |"
                 for o in model["objects"]]
    si = model.get("self_identification")
    if si:
        top = max(si["raw_winner_share"], key=si["raw_winner_share"].get)
        rows += ["", f"Self-identification of {si['sequences']} training sequences (chance {100 * si['chance']:.0f} %): "
                 f"normalised {100 * si['normalised']:.1f} %, raw sums {100 * si['raw']:.1f} % (raw sums hand "
                 f"{100 * si['raw_winner_share'][top]:.0f} % of all sequences to {top})."]
    return "\n".join(rows) + "\n"


COST_HEADING = "Cost, over each arm's chunks as they ran, hours apart (\"Cost, side by side\" below compares the arms):"
BEGIN, END = "<!-- protocol tables: generated from benchmarks/results/monty/protocol.json -->", "<!-- end of protocol tables -->"


def markdown(result: dict) -> str:
    """docs/monty.md's generated block: the protocol table, the cost table and the packet model."""
    state = "complete" if result["complete"] else f"partial: {result['tasks']['done']} of {result['tasks']['total']} tasks"
    return "\n".join([BEGIN, "", f"Run {state}.", "", table(result),
                      "The paper's predictions, per arm (`rankorder.monty.verdicts`):", "",
                      verdicts.table(result.get("verdicts", {})), COST_HEADING, "",
                      cost_table(result) if result["arms"] else "",
                      "The packet model (`train-packet`):", "", model_table(result.get("packet_model", {})), END])


SIDE_BEGIN = "<!-- side-by-side cost: generated from benchmarks/results/monty_cost.json -->"
SIDE_END = "<!-- end of side-by-side cost -->"


def side_by_side(cost: dict) -> str:
    """docs/monty.md's block of ``benchmarks/monty_cost.py``: each arm and stock run at the same time on the same
    episodes; CPU per Monty step (episodes only), its ratio, and the per-episode ratio with the protocol's steps."""
    rows = [SIDE_BEGIN, "", f"`{cost['command']}` ({cost['objects']} episodes per run, {cost['started']} to "
            f"{cost['finished']}):", "",
            "| arm | CPU ms per Monty step | stock's, at the same time | / stock | Monty steps per episode / stock "
            "(the protocol's, then) | CPU per episode / stock | both runs give the protocol's episodes |",
            "|---|---|---|---|---|---|---|"]
    for arm, a in cost["arms"].items():
        mine, stock = a["runs"][arm], a["runs"]["stock"]
        same = "yes" if mine["same_as_protocol"] and stock["same_as_protocol"] else "**no**"
        rows.append(f"| {arm} | {mine['cpu_ms_per_monty_step']:.1f} | {stock['cpu_ms_per_monty_step']:.1f} | "
                    f"{a['per_step_vs_stock']:.2f} | {a['protocol_steps_per_episode_vs_stock']:.2f} | "
                    f"{a['per_episode_vs_stock']:.2f} | {same} |")
    return "\n".join(rows + ["", SIDE_END])
