"""Each arm's composed Monty configuration differs from its parent's in its one named change, and nothing else."""

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from rankorder.monty import run

SM, LM = "experiment.config.monty_config.sensor_modules.sensor_module_0", \
    "experiment.config.monty_config.learning_modules.learning_module_0"
#: what each change touches, written out here independently of run.ARMS
EXPECTED = {
    "packet": ("stock", {f"{SM}._target_", f"{LM}.tolerances.patch.hsv", f"{LM}.tolerances.patch.principal_curvatures_log",
                         f"{LM}.tolerances.patch.rank_times", f"{LM}.feature_weights.patch.hsv",
                         f"{LM}.feature_weights.patch.principal_curvatures_log", f"{LM}.feature_weights.patch.rank_times"}),
    "packet-stdp": ("packet", {f"{LM}._target_", f"{LM}.stdp_evidence"}),
    "packet-stdp-lambda": ("packet-stdp", {f"{LM}.leak"}),
    "latency": ("stock", {f"{LM}._target_", f"{LM}.displacement"}),
    "all": ("packet-stdp-lambda", {f"{LM}.displacement"}),
}


def _flat(node, prefix="", out=None):
    out = {} if out is None else out
    if isinstance(node, dict):
        for k, v in node.items():
            _flat(v, f"{prefix}.{k}" if prefix else str(k), out)
    else:
        out[prefix] = node.tolist() if isinstance(node, np.ndarray) else node
    return out


def _config(arm, phase="eval", **kw):
    cfg = run.compose(phase, arm, data_path=Path("/data"), objects=["mug", "duck"], rotations=[[0, 0, 0]], seed=1,
                      exploration_steps=20, max_eval_steps=30, output_dir=Path("/out"), model_path=Path("/m"), **kw)
    return _flat({k: OmegaConf.to_container(cfg[k], resolve=True) for k in ("experiment", "rankorder")})


def _diff(a, b):
    return {k for k in set(a) | set(b) if a.get(k, "<absent>") != b.get(k, "<absent>")}


@pytest.mark.parametrize("arm", list(EXPECTED))
def test_each_arm_differs_from_its_parent_only_in_its_change(arm):
    parent, keys = EXPECTED[arm]
    assert run.ARMS[arm].parent == parent
    assert _diff(_config(arm), _config(parent)) == keys


def test_every_arm_is_tested_and_the_packet_arms_share_one_training():
    assert set(run.ARMS) == {"stock", *EXPECTED}
    assert {a: run.ARMS[a].training for a in run.ARMS} == {
        "stock": "stock", "latency": "stock",
        "packet": "packet", "packet-stdp": "packet", "packet-stdp-lambda": "packet", "all": "packet"}
    # the packet training runs the full LM: its training adds STDP weights and lambdas, whatever the switches
    t = _config(run.TRAININGS["packet"], "train")
    assert t[f"{LM}._target_"] == run.PACKET_LM and t[f"{SM}._target_"] == run.PACKET_SM


def test_stock_is_monty_s_protocol_and_training_has_no_noise():
    e, t = _config("stock"), _config("stock", "train")
    assert e[f"{LM}._target_"].endswith("EvidenceGraphLM") and e[f"{LM}.hypotheses_updater_args.max_nneighbors"] == 10
    assert e[f"{SM}.noise_params.location"] == 0.002 and e[f"{SM}.noise_params.features.hsv"] == 0.1
    assert e["rankorder.min_eval_steps"] == 20 and e["rankorder.max_total_steps"] == 300
    assert not any(k.startswith(f"{SM}.noise_params.") for k in t)
    assert _config("stock", location_noise=0.01)[f"{SM}.noise_params.location"] == 0.01
    assert not any(k.startswith(f"{SM}.noise_params.") for k in _config("stock", noise=False))
