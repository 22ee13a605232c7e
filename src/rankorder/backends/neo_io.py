"""Results as neo objects, and NIX files of them via nixio.

Layout: one ``neo.Segment`` per run; in it one ``neo.SpikeTrain`` per
population (and input) holding every spike of that population in every trial
of the run. Times are the step times within a trial (``step * dt``);
per-spike ``array_annotations`` give ``trial`` and ``neuron`` (the step is
``round(time / dt)``). A NIX
file costs a fixed time per neo object, so one object per neuron per trial
(the traversal test run: 400 trials x 204 neurons and inputs) is out of the
question; ``benchmarks/nix_spikes.py`` measures both layouts.

The block's annotations carry ``dt_s``, ``steps``, ``trials`` per segment and
the population sizes, so spikes come back as the ``Result`` had them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from rankorder import io
from rankorder.errors import RankorderError

LAYOUT = "rankorder-spikes-1"


def _segment(label: str, result):
    import neo
    import quantities as pq

    dt = result.network.dt
    seg = neo.Segment(name=label, steps=int(result.steps), trials=int(result.trials), backend=result.backend)
    for pop in sorted(result.spikes):
        s = np.asarray(result.spikes[pop], dtype=np.int64).reshape(-1, 3)
        st = neo.SpikeTrain(s[:, 1] * dt * pq.s, t_start=0 * pq.s, t_stop=result.steps * dt * pq.s, name=pop,
                            population=pop, size=int(result.network.size(pop)),
                            array_annotations={"trial": s[:, 0], "neuron": s[:, 2]})
        seg.spiketrains.append(st)
    return seg


def results_to_block(results: Mapping[str, object]):
    """``{label: Result}`` (all of one network) -> a ``neo.Block`` with one Segment per run."""
    import neo

    if not results:
        raise RankorderError("results_to_block needs at least one result")
    first = next(iter(results.values()))
    net = first.network
    block = neo.Block(name=net.name, layout=LAYOUT, dt_s=float(net.dt), backend=first.backend)
    for label, result in results.items():
        block.segments.append(_segment(label, result))
    return block


def result_to_block(result):
    """One Result as a ``neo.Block`` (one Segment named ``run``)."""
    return results_to_block({"run": result})


def write_results_nix(results: Mapping[str, object], path) -> Path:
    """Write ``{label: Result}`` to one NIX file, atomically."""
    from neo.io import NixIO

    block = results_to_block(results)

    def write(tmp: Path) -> None:
        tmp.unlink(missing_ok=True)
        with NixIO(str(tmp), mode="ow") as f:
            f.write_block(block)

    return io.atomic_write(Path(path), write)


def write_nix(result, path) -> Path:
    return write_results_nix({"run": result}, path)


class Spikes:
    """One run read back from NIX: ``spikes[pop]`` (n, 3) of (trial, step, neuron), sorted, and its shape."""

    def __init__(self, label: str, steps: int, trials: int, dt: float, spikes: dict[str, np.ndarray],
                 sizes: dict[str, int]):
        self.label, self.steps, self.trials, self.dt = label, steps, trials, dt
        self.spikes, self.sizes = spikes, sizes


def read_runs(path) -> dict[str, Spikes]:
    """Every run in a NIX file written by :func:`write_results_nix`: {label: Spikes}."""
    from neo.io import NixIO

    path = Path(path)
    if not path.exists():
        raise RankorderError(f"no such spike file: {str(path)!r}")
    with NixIO(str(path), mode="ro") as f:
        block = f.read_block()
    if block.annotations.get("layout") != LAYOUT:
        raise RankorderError(f"{str(path)!r} is not a rankorder spike file (layout "
                             f"{block.annotations.get('layout')!r}, expected {LAYOUT!r})")
    dt = float(block.annotations["dt_s"])
    out = {}
    for seg in block.segments:
        spikes, sizes = {}, {}
        for st in seg.spiketrains:
            pop = st.annotations["population"]
            a = st.array_annotations
            steps = np.rint(st.rescale("s").magnitude / dt).astype(np.int64)
            rows = np.column_stack([np.asarray(a.get("trial", []), dtype=np.int64), steps,
                                    np.asarray(a.get("neuron", []), dtype=np.int64)]).reshape(-1, 3)
            order = np.lexsort((rows[:, 2], rows[:, 1], rows[:, 0]))
            spikes[pop] = rows[order]
            sizes[pop] = int(st.annotations["size"])
        out[seg.name] = Spikes(seg.name, int(seg.annotations["steps"]), int(seg.annotations["trials"]), dt, spikes,
                               sizes)
    return out


def read_spikes(path, label: str | None = None) -> dict[str, np.ndarray]:
    """Spikes of one run in a NIX file: {population: (n, 3) (trial, step, neuron)} (the only or named run)."""
    runs = read_runs(path)
    if label is None:
        if len(runs) != 1:
            raise RankorderError(f"{str(path)!r} holds {len(runs)} runs ({sorted(runs)}); name one")
        return next(iter(runs.values())).spikes
    if label not in runs:
        raise RankorderError(f"{str(path)!r} has no run {label!r}; it has {sorted(runs)}")
    return runs[label].spikes
