"""The order the benchmark's tasks run in, and its progress bar on a resume."""

from pathlib import Path

import pytest

from rankorder.monty import benchmark

ARMS = ["packet", "packet-stdp", "latency"]


def _plan(seeds):
    s = benchmark.spec("10distinctobj", ARMS, seeds, objects=["mug", "duck"])
    return s, benchmark.plan(s, Path("/no/meshes/needed"))


@pytest.mark.parametrize("seeds", [1, 3, 60])
def test_trainings_then_the_training_pose_then_seed_by_seed_then_the_sweep(seeds):
    s, todo = _plan(seeds)
    stage = {"train": 0, "training_pose": 1, "protocol": 2}
    key = [(stage.get(t["kind"], stage.get(t.get("group"), 3)), t.get("seed", 0) if t.get("group") == "protocol"
            else 0) for t in todo]
    by_priority = sorted(range(len(todo)), key=lambda k: -todo[k]["priority"])  # stable, as Dask breaks ties
    assert [key[k] for k in by_priority] == sorted(key)
    assert len({t["priority"] for t in todo if t.get("group") == "protocol"}) == seeds


def test_the_sweep_runs_arm_by_arm_with_every_level_of_an_arm_together():
    s, todo = _plan(3)
    sweep = [t for t in todo if t.get("group", "").startswith("noise")]
    assert len(sweep) == len(s.arms) * (len(s.noise_levels) - 1) * s.eval_rotations
    order = sorted(sweep, key=lambda t: -t["priority"])
    arms = list(dict.fromkeys(t["arm"] for t in order))
    assert arms == s.arms == ["stock", *ARMS]
    for a in arms:  # an arm's tasks come one after another, both levels
        at = [k for k, t in enumerate(order) if t["arm"] == a]
        assert at == list(range(at[0], at[0] + len(at)))
        assert {t["location_noise"] for k, t in enumerate(order) if t["arm"] == a} == set(s.noise_levels[1:])
    # by priority itself, not by the order tasks are submitted in: Dask does not keep that order among equals
    per_arm = [sorted({t["priority"] for t in sweep if t["arm"] == a}) for a in s.arms]
    assert all(len(p) == 1 for p in per_arm) and [p[0] for p in per_arm] == sorted((p[0] for p in per_arm), reverse=True)
    assert len({p[0] for p in per_arm}) == len(s.arms)
    assert max(t["priority"] for t in sweep) < min(t["priority"] for t in todo if t.get("group") == "protocol")


def test_a_resumed_run_s_bar_starts_at_the_episodes_already_done(capfd):
    bar = benchmark._bar(3180, 1800, True)
    bar.close()
    assert bar.n == 1800
    assert "1800/3180" in capfd.readouterr().err
