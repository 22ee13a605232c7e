"""The paper's predictions by name, in the order that seeds their random streams (H1, H2, H3)."""

from __future__ import annotations

from rankorder import validation as check
from rankorder.experiments.predictions.base import Hypothesis
from rankorder.experiments.predictions.h1 import H1
from rankorder.experiments.predictions.h2 import H2
from rankorder.experiments.predictions.h3 import H3

REGISTRY: dict[str, Hypothesis] = {h.name: h for h in (H1(), H2(), H3())}
PREDICTIONS = tuple(REGISTRY)
VALUES = {name: h.values for name, h in REGISTRY.items()}
VALUE_NAME = {name: h.value_name for name, h in REGISTRY.items()}
PAPER = {name: h.paper for name, h in REGISTRY.items()}


def check_prediction(prediction: str) -> str:
    if prediction not in REGISTRY:
        raise check.RankorderError(f"prediction must be one of {', '.join(PREDICTIONS)}, got {prediction!r}")
    return prediction


def get(prediction: str) -> Hypothesis:
    return REGISTRY[check_prediction(prediction)]
