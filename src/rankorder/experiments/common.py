"""Shared pieces of the synthetic experiments: options and output files."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from rankorder import io
from rankorder import runs
from rankorder import validation as check
from rankorder.reports.metrics import FORMAT
from rankorder.reports.figures import pyplot  # noqa: F401 - the experiments' figures draw with it
from rankorder.synthetic import NOISE_MODELS


@dataclass(frozen=True)
class Options:
    """What every synthetic experiment takes from the command line."""

    seed: int = 0
    trials: int = 200          # test traversals per object
    train: int = 50            # training traversals per object
    backend: str = "algorithm"
    noise_model: str = "feature"
    timing: str = "relative"
    onset_jitter: float = 0.0  # every inter-contact interval times exp(N(0, onset_jitter)) (traversal, noise)
    contact_interval: float | None = None  # seconds between contact onsets (None: the network's contact period)
    progress: bool = False

    def __post_init__(self) -> None:
        from rankorder import budget

        for name, minimum in (("seed", 0), ("trials", 1), ("train", 1)):
            budget.bounded(check.count(getattr(self, name), name, minimum=minimum), name)
        if self.backend != "algorithm":  # two objects, each trained and tested
            budget.check(f"{self.trials:,} test and {self.train:,} training traversals per object on backend "
                         f"{self.backend!r}", budget.simulated_bytes(2 * (self.trials + self.train)))
        check.in_range(self.onset_jitter, "onset_jitter", 0.0, np.inf, hi_open=True)
        if self.contact_interval is not None:
            check.in_range(self.contact_interval, "contact_interval", 0.0, np.inf, lo_open=True, hi_open=True)
        from rankorder import backends

        if self.backend != "algorithm" and self.backend not in backends.names():
            known = ", ".join(("algorithm",) + backends.names())
            raise check.RankorderError(f"backend must be one of {known}, got {self.backend!r}")
        if self.noise_model not in NOISE_MODELS:
            raise check.RankorderError(f"noise_model must be one of {NOISE_MODELS}, got {self.noise_model!r}")
        from rankorder.algorithm.stdp import TIMINGS

        if self.timing not in TIMINGS:
            raise check.RankorderError(f"timing must be one of {', '.join(TIMINGS)}, got {self.timing!r}")

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("progress")
        return d


def check_backend_settings(backend: str, settings: dict) -> dict:
    """Refuse, before any work, backend settings the chosen backend does not take (``--target`` etc.)."""
    if not settings:
        return settings
    given = ", ".join(f"--{k} {v!r}" for k, v in settings.items())
    if backend == "algorithm":
        raise check.RankorderError(f"{given}: the 'algorithm' backend (host NumPy) takes no backend settings; "
                                   f"choose a simulator with --backend")
    from rankorder import backends

    declared = getattr(backends.get(backend), "SETTINGS", None)
    unknown = sorted(set(settings) - set(declared)) if declared is not None else []
    if unknown:
        raise check.RankorderError(f"backend {backend!r} takes no setting {unknown[0]!r} (given {given}); "
                                   f"its settings: {', '.join(declared) or 'none'}")
    return settings


def write_outputs(out: str | Path, name: str, result: dict, table: str,
                  figure: Callable[[Path], None]) -> Path:
    """Write the run directory ``out/name/`` (see :mod:`rankorder.runs`) in one rename.

    Always: ``result.json``, ``table.md``, ``name.png``, ``run.json``,
    ``metrics.json``. For a network run also ``network.json`` (the trained
    network), ``spikes.nix`` and ``training.nix``. Nothing appears at
    ``out/name`` until all of them are written.
    """
    trained = result.pop("_trained_network", None)
    parts = result.pop("_run", None)
    options = result.get("options", {})
    backend = options.get("backend", "algorithm")
    settings = {**parts["test"].settings, **parts["settings"]} if parts else {}  # backend's own, then given
    with runs.staging(Path(out) / name) as d:
        files = [f"{name}.png", "table.md", "result.json"]
        if trained is not None and parts is not None:  # a network run: spikes, counts, energy
            files += runs.write_network_run(d, network=trained, test=parts["test"], training=parts["training"],
                                            labels=parts["labels"], extra_metrics={"experiment": name})
        else:
            if trained is not None:
                runs.write_network(d, trained)
                files.append(runs.NETWORK_FILE)
            io.write_json(d / runs.METRICS_FILE, summary_metrics(name, result))
            files.append(runs.METRICS_FILE)
        io.atomic_write(d / f"{name}.png", figure)
        io.write_text(d / "table.md", table)
        io.write_json(d / "result.json", result)
        io.write_json(d / runs.RUN_FILE, runs.run_record(experiment=name, backend=backend, seed=options.get("seed"),
                                                         settings=settings, options=options,
                                                         files=files + [runs.RUN_FILE]))
    return Path(out) / name


def summary_metrics(name: str, result: dict) -> dict:
    """metrics.json of a run without spikes (the host algorithm, or an experiment of many runs)."""
    keep = {k: v for k, v in result.items() if k.endswith("_accuracy") or k in ("rows", "lambdas")}
    return {"format": FORMAT, "schema_version": 1, "experiment": name, "counts": None, **keep}


def pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


