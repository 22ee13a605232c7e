"""A prediction's task: which task, its sizes and noise, and the matchers' location tolerance."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from rankorder import validation as check
from rankorder.experiments import perturb, tactile, tasks

TASKS = ("synthetic", "tactile")


@dataclass(frozen=True)
class TaskParams:
    """Sizes and noise of a task instance; defaults keep each default run under a minute on 2 cores."""

    objects: int = 10           # objects (tactile meshes or synthetic family size)
    train: int = 30             # training sweeps per object (H3 synthetic: per class)
    test: int = 20              # test sweeps per object (H3 synthetic: per class)
    contacts: int = 10          # contacts per sweep generated (H1 truncates to k)
    feature_sigma: float = 0.1  # synthetic feature noise (additive, clipped at 0)
    velocity_noise: float = 0.05
    arrangement: str = "jitter"  # synthetic H1/H2 layout
    alphabet: int = 5
    n_features: int = 6
    classes: int = 4            # H3 synthetic
    parts: int = 4              # H3 synthetic
    part_length: int = 2        # H3 synthetic
    sensor: str = "ring"        # tactile: what the fingertip reads (tactile.SENSORS)
    perturbation: str = "none"  # at inference, on test sweeps (perturb.PERTURBATIONS)
    perturbation_size: float | None = None  # None: the perturbation's default size

    @classmethod
    def from_dict(cls, d: dict | None) -> "TaskParams":
        d = dict(d or {})
        known = {f.name for f in fields(cls)}
        for key in d:
            if key not in known:
                raise check.RankorderError(f"unknown task parameter {key!r}; known: {', '.join(sorted(known))}")
        p = cls(**d)
        for name in ("objects", "train", "test", "alphabet", "classes", "parts"):
            check.count(getattr(p, name), name)
        check.count(p.contacts, "contacts", minimum=2)
        check.count(p.n_features, "n_features", minimum=2)
        check.count(p.part_length, "part_length", minimum=2)
        check.in_range(p.feature_sigma, "feature_sigma", 0.0, np.inf, hi_open=True)
        check.in_range(p.velocity_noise, "velocity_noise", 0.0, np.inf, hi_open=True)
        if p.arrangement not in tasks.ARRANGEMENTS:
            raise check.RankorderError(f"arrangement must be one of {tasks.ARRANGEMENTS}, got {p.arrangement!r}")
        tactile.check_sensor(p.sensor)
        perturb.check_perturbation(p.perturbation, p.perturbation_size)
        return p

    def for_task(self, task: str) -> "TaskParams":
        """These parameters, refused where the task cannot take them (a sensor other than the default off the
        meshes)."""
        check_task(task)
        if task != "tactile" and self.sensor != TaskParams.sensor:
            raise check.RankorderError(f"sensor {self.sensor!r} applies to the tactile task only, got task {task!r}")
        return self


def check_task(task: str) -> str:
    if task not in TASKS:
        raise check.RankorderError(f"task must be one of {', '.join(TASKS)}, got {task!r}")
    return task


def radius(task: str) -> float:
    """The matchers' location tolerance: half the synthetic spacing (2); 0.8 tactile readings (0.6)."""
    return 1.0 if task == "synthetic" else tactile.Sensor().spacing * 0.8
