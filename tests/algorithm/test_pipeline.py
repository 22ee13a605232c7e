"""PipelineClassifier's displacement cue, worked out by hand."""

import numpy as np
import pytest

from rankorder.algorithm.pipeline import PipelineClassifier

EYE = np.eye(3)


def test_displacement_spread_predicts_each_training_transition_from_the_others():
    """Two classes, one traversal of three contacts each, the two transitions of a traversal far apart in
    feature space (squared distance 4 against 2 * feature_scale**2 = 1/8: weight e^-32). Left out, each
    transition is predicted by the other one of its class: displacements 1 and 2 (onset gaps of 1 s and 2 s,
    direction 0, velocity 1) give a residual of (2 - 1)^2 = 1 for every transition. Predicted from itself too,
    the residual would be about e^-64 and the spread only its floor 1e-4 * mean |d|^2."""
    x = np.stack([EYE, EYE[::-1]])                       # (2 traversals, 3 contacts, 3 features)
    onsets = np.array([[0.0, 1.0, 3.0], [0.0, 2.0, 3.0]])  # displacements (1, 2) and (2, 1)
    clf = PipelineClassifier().fit(x, np.array([0, 1]), onsets, 0.0)
    mean_sq = (1 + 4) / 2                                # mean |d|^2 of each class's two transitions
    assert clf.disp_var_ == pytest.approx(1.0 + 1e-4 * mean_sq + 1e-12, rel=1e-9)
    # not left out (a query that is not a training transition): the nearer transition wins outright
    pairs = np.concatenate([x[:, :-1], x[:, 1:]], axis=-1)
    assert clf._predict_disp(pairs[:1], 0)[0, :, 0] == pytest.approx([1.0, 2.0], abs=1e-9)
