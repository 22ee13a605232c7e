"""Grading a configuration's results against the reference's: exact, within tolerance, or fail, with the
measured error.

Measured, over every run of a scenario (docs/semantics.md, "Conformance levels"):

- ``spikes_differ``: spikes in one result and not in the other, over every population and trial: the
  reference's spikes missing from the result (``spikes_missing``) plus the result's spikes the reference
  lacks (``spikes_extra``); per population in ``spikes_by_population`` ({population: [missing, extra]});
  a spike is (trial, step, neuron), so a spike moved to another trial or population is one missing and one
  extra;
- ``count``: the largest difference of one neuron's spike count in one trial;
- ``first_step``: the largest difference of one neuron's first spike step, where both fire;
- ``weight``: the largest weight difference, relative to ``[w_min, w_max]`` (at the end of each run, and
  after every step where both results recorded the weight history);
- ``weight_mean``: the mean weight difference on existing synapses, relative to ``[w_min, w_max]``;
- ``weight_bias_steps``: the mean signed weight difference (result minus reference) on existing synapses,
  in steps of the projection's fixed-point weight mantissa (``rankorder.fixed_point.quantise``; None where
  the network has no fixed-point form), at the end of each run; the one of largest magnitude, with its sign.

``exact``: no spike differs and every weight is equal to 1e-9 relative. ``within``: every measured error
that the tolerances name is at most its tolerance (``first_step`` may be declared per population, as
{population: steps}; ``weight_bias_steps`` bounds its magnitude, and None exceeds every bound); spikes that
differ need a spike tolerance (``count`` or ``spikes_differ``) and weights that differ a spread tolerance
(``weight`` or ``weight_mean``). Otherwise ``fail``.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

EXACT_WEIGHT_RTOL = 1e-9
ERRORS = ("spikes_differ", "count", "first_step", "weight", "weight_mean", "weight_bias_steps")
#: tolerances that bound how spikes differ, and how far weights spread
SPIKE_TOLERANCES = ("spikes_differ", "count")
SPREAD_TOLERANCES = ("weight", "weight_mean")


def first_spike_steps(raster: np.ndarray) -> np.ndarray:
    """(trials, neurons): each neuron's first spike step in each trial of a raster, -1 where it never fires."""
    return np.where(raster.any(axis=1), raster.argmax(axis=1), -1)


def _mantissa_gains(network) -> dict[str, float] | None:
    """Mantissa steps per model weight unit of each plastic projection (None: no fixed-point form)."""
    from rankorder.errors import RankorderError
    from rankorder.fixed_point import quantise

    if not network.plastic_projections:
        return {}
    try:
        q = quantise(network)
    except RankorderError:
        return None
    return {p.name: q.projs[p.name].gain for p in network.plastic_projections}


def measure(refs: Sequence, gots: Sequence) -> dict:
    """The errors of ``gots`` against ``refs`` (one Result per run), worst over the runs; ``first_step`` also
    per population (``first_step_by_population``)."""
    err = {k: 0 for k in ERRORS}
    err.update(weights_equal=True, spikes_missing=0, spikes_extra=0, spikes_by_population={})
    by_pop: dict[str, int] = {}
    gains = _mantissa_gains(refs[0].network) if refs else {}
    for ref, got in zip(refs, gots, strict=True):
        if (ref.steps, ref.trials) != (got.steps, got.trials):
            raise ValueError(f"runs differ in shape: {ref.steps, ref.trials} against {got.steps, got.trials}")
        if set(ref.spikes) != set(got.spikes):
            raise ValueError(f"results record different populations: {sorted(ref.spikes)} against "
                             f"{sorted(got.spikes)}")
        for pop in ref.spikes:
            ref_spikes = set(map(tuple, ref.spikes[pop].tolist()))
            got_spikes = set(map(tuple, got.spikes[pop].tolist()))
            missing, extra = len(ref_spikes - got_spikes), len(got_spikes - ref_spikes)
            err["spikes_missing"] += missing
            err["spikes_extra"] += extra
            err["spikes_differ"] += missing + extra
            seen = err["spikes_by_population"].setdefault(pop, [0, 0])
            seen[0] += missing
            seen[1] += extra
            err["count"] = max(err["count"], int(np.abs(ref.counts(pop) - got.counts(pop)).max(initial=0)))
            first_ref, first_got = first_spike_steps(ref.raster(pop)), first_spike_steps(got.raster(pop))
            both = (first_ref >= 0) & (first_got >= 0)
            moved = int(np.abs(first_ref[both] - first_got[both]).max(initial=0))
            by_pop[pop] = max(by_pop.get(pop, 0), moved)
        for name, w_ref in ref.weights.items():
            w_got = got.weights[name]
            proj = ref.network.projection(name)
            diff = np.abs(w_got - w_ref)
            if not np.allclose(w_got, w_ref, rtol=EXACT_WEIGHT_RTOL, atol=1e-12):
                err["weights_equal"] = False
            span = max(proj.plasticity.w_max - proj.plasticity.w_min, 1e-12)
            err["weight"] = max(err["weight"], float(diff.max(initial=0.0) / span))
            on_synapses = diff[proj.mask]
            err["weight_mean"] = max(err["weight_mean"], float(on_synapses.mean() / span) if on_synapses.size else 0.0)
            if gains is None:
                err["weight_bias_steps"] = None
            elif err["weight_bias_steps"] is not None and on_synapses.size:
                bias = float((w_got - w_ref)[proj.mask].mean() * gains[name])
                if abs(bias) > abs(err["weight_bias_steps"]):
                    err["weight_bias_steps"] = bias
            if ref.weight_history is not None and got.weight_history is not None:  # both recorded every step
                history_ref, history_got = ref.weight_history[name], got.weight_history[name]
                if not np.allclose(history_got, history_ref, rtol=EXACT_WEIGHT_RTOL, atol=1e-12):
                    err["weights_equal"] = False
                err["weight"] = max(err["weight"], float(np.abs(history_got - history_ref).max(initial=0.0) / span))
    err["first_step"] = max(by_pop.values(), default=0)
    err["first_step_by_population"] = by_pop
    return err


def depths(network) -> dict[str, int]:
    """Each population's layer: 1 + the longest chain of populations between it and an input (1: fed by
    inputs only). In a cycle the chain is cut at the number of populations."""
    pops = [p.name for p in network.populations]
    into = {n: {pr.pre for pr in network.projections if pr.post == n and pr.pre in pops} for n in pops}
    depth = {n: 1 for n in pops}
    for _ in range(len(pops)):
        depth = {n: min(len(pops), 1 + max((depth[pre] for pre in into[n]), default=0)) for n in pops}
    return depth


def widen_first_step(tolerances: Mapping, network, lag_per_layer: int) -> dict:
    """``tolerances`` with ``first_step`` per population, widened by exactly ``lag_per_layer`` per layer beyond
    the first: a population at depth d (``depths``) gets ``first_step + lag_per_layer * (d - 1)``."""
    tol = dict(tolerances)
    if lag_per_layer and "first_step" in tol:
        base = tol["first_step"]
        tol["first_step"] = {n: base + lag_per_layer * (d - 1) for n, d in depths(network).items()}
    return tol


def grade(err: Mapping, tolerances: Mapping) -> str:
    """"exact", "within" (every tolerance met) or "fail"; no tolerances: exact or fail."""
    if err["spikes_differ"] == 0 and err["weights_equal"]:
        return "exact"
    if not tolerances:
        return "fail"
    for name, tol in tolerances.items():
        if name not in ERRORS:
            continue  # e.g. "decisions": checked by the backend's own tests
        if name == "first_step" and isinstance(tol, Mapping):
            if any(d > tol.get(pop, 0) for pop, d in err["first_step_by_population"].items()):
                return "fail"
        elif name == "weight_bias_steps":
            if err[name] is None or abs(err[name]) > tol:
                return "fail"
        elif err[name] > tol:
            return "fail"
    if err["spikes_differ"] and not any(t in tolerances for t in SPIKE_TOLERANCES):
        return "fail"
    if not err["weights_equal"] and not any(t in tolerances for t in SPREAD_TOLERANCES):
        return "fail"
    return "within"


def reaches_w_max(network, runs: Sequence[Mapping], reference) -> bool:
    """Whether a learning run of the reference clips a weight at ``w_max`` at some step."""
    compiled = reference.compile(network)
    for run in runs:
        r = compiled.run(**dict(run, record_weights=True))
        for name, h in (r.weight_history or {}).items():
            if run.get("learning") and (h >= network.projection(name).plasticity.w_max).any():
                return True
    return False


#: conditions a configuration may declare as limits: name -> test on (network, runs, reference backend)
CONDITIONS = {"w_max reached": reaches_w_max}


def activity(refs: Sequence, runs: Sequence[Mapping]) -> list[str]:
    """What a scenario's reference results fail to show: a population that never spikes, a learning run whose
    weights do not change. Empty: the scenario is active."""
    problems = []
    net = refs[0].network
    for p in net.populations:
        if not any(len(r.spikes[p.name]) for r in refs):
            problems.append(f"population {p.name!r} never spikes")
    before = {p.name: np.array(p.weights, float) * p.mask for p in net.plastic_projections}
    for r, run in zip(refs, runs):
        if run.get("learning") and before and all(np.array_equal(before[n], r.weights[n]) for n in before):
            problems.append("a learning run changes no weight")
        before = {n: w for n, w in r.weights.items()}
    return problems
