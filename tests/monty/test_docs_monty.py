"""docs/monty.md's result tables are the ones benchmarks/monty_docs.py generates from the committed protocol.json."""

import json
from pathlib import Path

from rankorder.monty import summary

ROOT = Path(__file__).resolve().parents[2]
PROTOCOL = ROOT / "benchmarks" / "results" / "monty" / "protocol.json"


def test_docs_tables_are_generated_from_the_committed_protocol():
    text = (ROOT / "docs" / "monty.md").read_text()
    block = text[text.index(summary.BEGIN):text.index(summary.END) + len(summary.END)]
    assert block == summary.markdown(json.loads(PROTOCOL.read_text()))


def test_committed_protocol_holds_its_episodes_and_counts_them():
    result = json.loads(PROTOCOL.read_text())
    assert len(result["objects"]) >= 10
    for arm, a in result["arms"].items():
        eps = result["episodes"][f"protocol/{arm}"]
        assert a["episodes"] == len(eps) and a["accuracy"] == sum(e["correct"] for e in eps) / len(eps)
        pv = a["paired_vs_stock"]
        assert pv["arm_only"] + pv["stock_only"] <= pv["episodes"] == len(eps)



def test_docs_side_by_side_cost_is_generated_from_the_committed_run_and_each_run_gave_the_protocols_episodes():
    cost = json.loads((ROOT / "benchmarks" / "results" / "monty_cost.json").read_text())
    text = (ROOT / "docs" / "monty.md").read_text()
    block = text[text.index(summary.SIDE_BEGIN):text.index(summary.SIDE_END) + len(summary.SIDE_END)]
    assert block == summary.side_by_side(cost)
    for arm, a in cost["arms"].items():
        runs = a["runs"]
        assert all(r["same_as_protocol"] for r in runs.values())
        per_step = {n: 1000 * r["episodes_cpu_s"] / sum(e["monty_steps"] for e in r["episodes"]) for n, r in runs.items()}
        assert abs(a["per_step_vs_stock"] - per_step[arm] / per_step["stock"]) < 1e-9
        assert a["per_episode_vs_stock"] == a["per_step_vs_stock"] * a["protocol_steps_per_episode_vs_stock"]
