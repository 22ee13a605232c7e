"""The synthetic experiments on the spiking network (``--backend numpy|brian2|...``).

One network is compiled once per experiment run and serves every trial:
one learning run per class (its traversals back to back, teacher bias on),
then one batched test run with learning off. The decision is read from the
accumulator population's spikes.
"""

from __future__ import annotations

import numpy as np

from rankorder import backends
from rankorder.errors import RankorderError
from rankorder.experiments.common import Options
from rankorder.traversal import params_of, plastic, train_and_test, traversal_network


def class_weights(net, weights: dict[str, np.ndarray]) -> np.ndarray:
    """(classes, n, n): the learned weight of previous-packet neuron i onto feature j's detectors."""
    p = params_of(net)
    return np.stack([weights[plastic(c)][:, :: p.levels] for c in range(p.n_classes)])


def network_decisions(options: Options, train_x: np.ndarray, train_y: np.ndarray, test_x: np.ndarray,
                      onsets: np.ndarray | None = None, train_onsets: np.ndarray | None = None,
                      test_onsets: np.ndarray | None = None, **backend_options) -> dict:
    """The network's decisions on ``test_x`` after training on ``train_x``.

    ``train_onsets`` / ``test_onsets`` (per traversal) give irregular contact
    times; ``onsets`` (one vector, the algorithm's regular period) is not
    used by the network, which keeps its own regular period when no
    per-traversal onsets are given.
    """
    if options.timing != "relative":
        raise RankorderError(f"the network form implements the relative-timing reading; got timing "
                             f"{options.timing!r} with backend {options.backend!r}")
    classes = np.unique(train_y)
    if not np.array_equal(classes, np.arange(classes.size)):
        raise RankorderError(f"network experiments need labels 0..C-1, got {classes.tolist()}")
    net = traversal_network(train_x.shape[2], classes.size, contacts=train_x.shape[1])
    compiled = backends.get(options.backend).compile(net, **backend_options)
    training: list = []
    result = train_and_test(compiled, train_x, train_y, test_x, training, train_onsets, test_onsets)
    return {"pred": result.decisions(), "weights": class_weights(net, compiled.weights), "result": result,
            "training": training, "trained": net.with_weights(compiled.weights), "settings": dict(backend_options)}
