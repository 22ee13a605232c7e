"""Training the traversal network class by class (the teacher's biases), then its test batch."""

from __future__ import annotations

import numpy as np

from rankorder.model.network import Network
from rankorder.traversal.network import SILENT
from rankorder.traversal.parameters import detector, params_of
from rankorder.traversal.stimuli import check_onsets, test_stimulus, training_stimulus


def teacher_bias(net: Network, cls: int) -> dict[str, np.ndarray]:
    """Biases for training class ``cls``: its ``teach`` relays on (its detectors fire at every gate), the other
    classes' detectors silenced (``TraversalParams.silence``), ``flush`` off."""
    p = params_of(net)
    size = p.n_features * p.levels
    teach = np.full(p.teachers, -SILENT)
    first_teacher = 0 if p.shared_teacher else cls * p.n_features
    teach[first_teacher:first_teacher + p.n_features] = 0.0
    out = {detector(c): np.full(size, 0.0 if c == cls else -p.silence) for c in range(p.n_classes)}
    return {**out, "teach": teach, "flush": np.full(1, -SILENT)}


def train(compiled, train_x: np.ndarray, train_y: np.ndarray, training: list | None = None, train_onsets=None):
    """Train ``compiled`` (a compiled traversal network) class by class: one learning run per class, over its
    traversals ``train_x[train_y == c]``, with that class's teacher on.

    ``training``, if given, receives the learning runs' Results in order.
    ``train_onsets`` (traversals, contacts), seconds: when each contact
    arrives (default: the regular contact period).
    """
    net = compiled.network
    if train_onsets is not None:  # refused before any run, with the traversal's index among all of them
        check_onsets(net, train_onsets, len(train_x), "training traversal")
    for c in range(params_of(net).n_classes):
        class_onsets = None if train_onsets is None else np.asarray(train_onsets)[train_y == c]
        stim, steps = training_stimulus(net, train_x[train_y == c], class_onsets)
        result = compiled.run(steps, stim, learning=True, bias=teacher_bias(net, c))
        if training is not None:
            training.append(result)


def train_and_test(compiled, train_x: np.ndarray, train_y: np.ndarray, test_x: np.ndarray,
                   training: list | None = None, train_onsets=None, test_onsets=None):
    """:func:`train` ``compiled``, then run the test batch ``test_x`` (``test_onsets`` as ``train_onsets``)."""
    net = compiled.network
    if train_onsets is not None:  # both refused before any run, the training's first (train checks it again)
        check_onsets(net, train_onsets, len(train_x), "training traversal")
    if test_onsets is not None:
        check_onsets(net, test_onsets, len(test_x), "test traversal")
    train(compiled, train_x, train_y, training, train_onsets)
    stim, steps = test_stimulus(net, test_x, test_onsets)
    return compiled.run(steps, stim, learning=False)
