"""The paper's three predictions, per arm, in the words the protocol's numbers allow.

Each verdict is one of: the arm differs from stock in the direction the paper
predicts ("supports"), in the other direction ("against"), "no difference
detected" (the budget was reached and the paired test and the interval over
objects both include no difference), or "no evidence at this budget" (fewer
episodes than the budget the protocol sets). A paired test that is significant
while the interval over objects includes zero is reported as such: the result
then rests on a few objects and does not generalise over them.

- H3 (held-out generalisation): accuracy at Monty's random evaluation rotations,
  none of which was trained; exact McNemar against stock, bootstrap over objects.
  Monty's protocol holds out rotations, not the paper's held-out arrangements.
- H1 (fewer contacts): the difference in matching steps to reach stock's
  accuracy after 8 steps, arm minus stock, bootstrapped over objects with the
  target recomputed in each resample; the paper predicts fewer.
- H2 (noise): the drop in accuracy from the lowest to the highest location
  noise, arm minus stock, on seed 0's paired episodes, bootstrapped over
  objects; the paper predicts a smaller drop. An arm that starts below stock
  at the lowest noise (the interval over objects of its difference there below
  zero) has less to lose: a smaller drop is then "smaller drop, from a lower
  start", not support; a larger drop from above stock is "larger drop, from a
  higher start", not evidence against.
"""

from __future__ import annotations

from rankorder.monty import stats

ALPHA = 0.05
MIN_EPISODES = 300          # the protocol's budget for H1 and H3: 10 objects x 10 rotations x 3 seeds
MIN_SWEEP_EPISODES = 100    # per arm and noise level (seed 0: 10 objects x 10 rotations)


def _word(lo, hi, favours_low: bool, p: float | None = None) -> str:
    """The verdict from a 95 % interval (and a paired p where there is one); ``favours_low``: the paper predicts < 0."""
    if lo is None:
        return "no evidence at this budget"
    below, above = hi < 0, lo > 0
    if p is not None and p < ALPHA and not (below or above):
        return "paired test only: not over objects"
    if not (below or above) or (p is not None and p >= ALPHA):
        return "no difference detected"
    return "supports" if below == favours_low else "against"


def _h3(a: dict) -> dict:
    pv = a["paired_vs_stock"]
    basis = (f"{100 * pv['difference']:+.1f} points vs stock, 95 % CI over objects "
             f"{_fmt_ci(pv['difference_ci95_objects'], 100, '+.1f')}, McNemar p {pv['p']:.3g}, {a['episodes']} episodes")
    if a["episodes"] < MIN_EPISODES:
        return {"verdict": "no evidence at this budget", "basis": basis}
    lo, hi = pv["difference_ci95_objects"]
    return {"verdict": _word(lo, hi, favours_low=False, p=pv["p"]), "basis": basis}


def _h1(eps, base, max_steps: int, contacts: int) -> dict:
    def diff(x, y):
        target = stats.curve(y, max_steps)[min(contacts, max_steps)]
        sx, sy = stats.steps_to(stats.curve(x, max_steps), target), stats.steps_to(stats.curve(y, max_steps), target)
        return None if sx is None or sy is None else sx - sy

    point = diff(eps, base)
    lo, hi = stats.bootstrap(eps, base, diff)
    basis = (f"steps to stock's {contacts}-step accuracy, arm - stock: "
             f"{'never reached' if point is None else f'{point:+d}'}, 95 % CI over objects {_fmt_ci([lo, hi], 1, '+.0f')}")
    if len(eps) < MIN_EPISODES:
        return {"verdict": "no evidence at this budget", "basis": basis}
    if point is None:
        return {"verdict": "against", "basis": basis}
    return {"verdict": _word(lo, hi, favours_low=True), "basis": basis}


def _h2(groups: dict, arm: str, levels: list[float], standard: float) -> dict:
    def at(level, name):
        group = "protocol" if level == standard else f"noise{level}"
        return [e for e in groups.get((group, name), []) if e["seed"] == 0]

    lo_l, hi_l = min(levels), max(levels)
    sets = {(lv, n): at(lv, n) for lv in (lo_l, hi_l) for n in (arm, "stock")}
    if len(levels) < 3 or any(len(at(lv, n)) < MIN_SWEEP_EPISODES for lv in levels for n in (arm, "stock")):
        done = min((len(at(lv, n)) for lv in levels for n in (arm, "stock")), default=0)
        return {"verdict": "no evidence at this budget",
                "basis": f"{len(levels)} noise levels, fewest episodes at a level {done} (need {MIN_SWEEP_EPISODES})"}

    def key(e):
        return e["rotation"], e["object"]

    # one episode list per arm, paired by (rotation, object), carrying both levels' outcomes
    def joined(name):
        high = {key(e): e["correct"] for e in sets[(hi_l, name)]}
        return [{**e, "high": high[key(e)]} for e in sets[(lo_l, name)] if key(e) in high]

    def drop(eps):
        return stats.accuracy(eps) - (sum(e["high"] for e in eps) / len(eps) if eps else float("nan"))

    a, s = stats.paired(joined(arm), joined("stock"))
    point = drop(a) - drop(s)
    lo, hi = stats.bootstrap(a, s, lambda x, y: drop(x) - drop(y))
    start = stats.accuracy(a) - stats.accuracy(s)
    start_ci = stats.bootstrap(a, s, lambda x, y: stats.accuracy(x) - stats.accuracy(y))
    basis = (f"accuracy drop from {lo_l} to {hi_l} m, arm - stock: {100 * point:+.1f} points, "
             f"95 % CI over objects {_fmt_ci([lo, hi], 100, '+.1f')}, {len(a)} paired episodes; at {lo_l} m, "
             f"arm - stock {100 * start:+.1f} points, {_fmt_ci(start_ci, 100, '+.1f')}")
    word = _word(lo, hi, favours_low=True)
    if start_ci[0] is not None and word == "supports" and start_ci[1] < 0:
        word = "smaller drop, from a lower start"     # less to lose, not a more graceful degradation
    elif start_ci[0] is not None and word == "against" and start_ci[0] > 0:
        word = "larger drop, from a higher start"     # more to lose
    return {"verdict": word, "basis": basis}


def _fmt_ci(pair, scale, fmt) -> str:
    lo, hi = pair
    return "n/a" if lo is None else f"[{format(scale * lo, fmt)}, {format(scale * hi, fmt)}]"


def judge(result: dict, groups: dict, max_steps: int) -> dict:
    """Every rankorder arm's verdict on H1, H2 and H3 against stock; ``groups`` holds episodes with their curves."""
    base = groups.get(("protocol", "stock"), [])
    spec = result["spec"]
    out = {}
    for name, a in result["arms"].items():
        if name == "stock":
            continue
        out[name] = {"H1": _h1(groups[("protocol", name)], base, max_steps, result["contacts"]),
                     "H2": _h2(groups, name, spec["noise_levels"], spec["noise_standard"]),
                     "H3": _h3(a)}
    return out


def table(verdicts: dict) -> str:
    if not verdicts:
        return "No rankorder arm has been evaluated yet.\n"
    rows = ["| arm | H1: fewer matching steps | H2: smaller drop under location noise | H3: held-out rotations |",
            "|---|---|---|---|"]
    for name, v in verdicts.items():
        rows.append(f"| {name} | " + " | ".join(f"**{v[h]['verdict']}** ({v[h]['basis']})" for h in ("H1", "H2", "H3"))
                    + " |")
    return "\n".join(rows) + "\n"
