"""The arms as one table of changes, and composing and running one Monty experiment of one arm.

Every arm is its parent's configuration with exactly one named change
(:data:`ARMS`); :func:`compose` builds the stock configuration from Hydra and
applies the chain of changes from ``stock`` down to the arm, so no setting
can differ between an arm and its parent except the ones its change names
(``tests/monty/test_plugin_arms.py`` checks the composed configurations).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
# Mesa's llvmpipe renders in the calling thread, as OMP_NUM_THREADS=1 keeps one thread per worker process; with a
# worker per core, its default (a rasterizer thread per CPU) only contends: 1.5-7.5 % more CPU for the same episodes
# (benchmarks/monty_render_threads.py). Mesa reads it when the first GL context is made, after this import.
os.environ.setdefault("LP_NUM_THREADS", "0")

SM = "experiment.config.monty_config.sensor_modules.sensor_module_0"
LM = "experiment.config.monty_config.learning_modules.learning_module_0"
PACKET_SM = "rankorder.monty.sensor.RankOrderSM"
PACKET_LM = "rankorder.monty.learning.RankOrderLM"
TOTAL_STEPS_PER_MATCHING_STEP = 10  # Monty's termination: 500 matching steps, 5000 Monty steps
N_NEURONS = 9  # len(rankorder.monty.features.NEURONS), kept here so composing imports no plugin module


@dataclass(frozen=True)
class Arm:
    parent: str | None
    change: str                           # what the arm changes, in words (docs/monty.md's table)
    settings: dict = field(default_factory=dict)   # dotted config key -> value, applied on the parent's
    training: str = "stock"               # the training run whose model the arm evaluates


_PACKET_FEATURES = {
    f"{SM}._target_": PACKET_SM,
    # 2.5 ms per neuron: two ranks of a nine-neuron packet (tau_base 10 ms)
    f"{LM}.tolerances": {"patch": {"rank_times": f"${{np.array:{[0.0025] * N_NEURONS}}}"}},
    f"{LM}.feature_weights": {"patch": {"rank_times": f"${{np.ones:{N_NEURONS}}}", "pose_vectors": "${np.ones:3}"}},
}
_LATENCY = {f"{LM}._target_": PACKET_LM, f"{LM}.displacement": "latency"}

ARMS: dict[str, Arm] = {
    "stock": Arm(None, "tbp.monty's CameraSM and EvidenceGraphLM as its benchmark configures them"),
    "packet": Arm("stock", "features: the rank-order packet replaces HSV and curvature", _PACKET_FEATURES, "packet"),
    "packet-stdp": Arm("packet", "evidence: normalised STDP alignment added to Monty's",
                       {f"{LM}._target_": PACKET_LM, f"{LM}.stdp_evidence": True}, "packet"),
    "packet-stdp-lambda": Arm("packet-stdp", "accumulation: the learned lambda leak replaces Monty's sum",
                              {f"{LM}.leak": True}, "packet"),
    "latency": Arm("stock", "displacement: length decoded from step timing (jumps kept)", _LATENCY, "stock"),
    "all": Arm("packet-stdp-lambda", "displacement: length decoded from step timing (jumps kept)",
               {f"{LM}.displacement": "latency"}, "packet"),
}
#: training run -> the arm whose configuration trains it (packet arms share one: training is switch-free)
TRAININGS = {"stock": "stock", "packet": "packet-stdp-lambda"}


def chain(arm: str) -> list[str]:
    """``stock`` down to ``arm``."""
    out = []
    while arm is not None:
        out.append(arm)
        arm = ARMS[arm].parent
    return out[::-1]


def settings(arm: str) -> dict:
    """Every setting the arm's chain changes on stock, later changes overriding earlier ones."""
    out: dict = {}
    for a in chain(arm):
        out.update(ARMS[a].settings)
    return out


def compose(phase: str, arm: str, *, data_path: Path, objects: list[str], rotations: list[list[float]],
            seed: int, exploration_steps: int, max_eval_steps: int, output_dir: Path, model_path: Path | None = None,
            location_noise: float = 0.002, noise: bool = True):
    """The Hydra configuration of one training (``phase="train"``) or evaluation run of ``arm``."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from omegaconf import OmegaConf, open_dict

    import tbp.monty.hydra  # noqa: F401  (registers Monty's resolvers)

    with initialize_config_module(config_module="rankorder.monty.conf", version_base=None):
        cfg = hydra_compose(config_name="rankorder_experiment", overrides=[f"experiment=rankorder_{phase}"])
    OmegaConf.update(cfg, "rankorder", {
        "data_path": str(data_path), "objects": list(objects), "rotations": [list(map(float, r)) for r in rotations],
        "epochs": len(rotations), "seed": int(seed), "exploration_steps": int(exploration_steps),
        "max_eval_steps": int(max_eval_steps), "max_total_steps": TOTAL_STEPS_PER_MATCHING_STEP * int(max_eval_steps),
        "output_dir": str(output_dir),
        "model_path": str(model_path) if model_path else ""}, merge=True)
    with open_dict(cfg):
        for key, value in settings(arm).items():
            OmegaConf.update(cfg, key, value, merge=False)
        if phase == "eval" and noise:
            OmegaConf.update(cfg, f"{SM}.noise_params.location", float(location_noise), merge=False)
        else:  # Monty trains without sensor noise; a noise-free evaluation likewise
            OmegaConf.update(cfg, f"{SM}.noise_params", {}, merge=False)
    return cfg


def run(cfg, on_episode=None) -> float:
    """Run the composed experiment; returns its process CPU time in seconds."""
    from tbp.monty.hydra import instantiate_experiment

    from rankorder.monty import experiments

    Path(cfg.rankorder.output_dir).mkdir(parents=True, exist_ok=True)
    experiments.ON_EPISODE[:] = [on_episode] if on_episode else []
    t0 = time.process_time()
    experiment = instantiate_experiment(cfg.experiment)
    with experiment:
        experiment.run()
    return time.process_time() - t0
