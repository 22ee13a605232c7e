"""Comparing a backend's results with the reference's, at a declared level."""

from __future__ import annotations

import numpy as np

from tests.conformance.levels import EXACT_WEIGHT_RTOL


def run_all(backend, settings, net, runs):
    compiled = backend.compile(net, **settings)
    return [compiled.run(**r) for r in runs]


def assert_exact(ref, got, label=""):
    assert ref.steps == got.steps and ref.trials == got.trials
    for pop in ref.spikes:
        a, b = ref.spikes[pop], got.spikes[pop]
        if not np.array_equal(a, b):
            only_ref = set(map(tuple, a)) - set(map(tuple, b))
            only_got = set(map(tuple, b)) - set(map(tuple, a))
            raise AssertionError(f"{label} population {pop!r}: spike sets differ; only in reference "
                                 f"{sorted(only_ref)[:5]}, only in backend {sorted(only_got)[:5]}")
    assert ref.weights.keys() == got.weights.keys()
    for name in ref.weights:
        np.testing.assert_allclose(got.weights[name], ref.weights[name], rtol=EXACT_WEIGHT_RTOL, atol=1e-12,
                                   err_msg=f"{label} weights {name!r}")


def assert_statistical(ref, got, tol, label=""):
    """Per-neuron spike counts within ``tol['count']``, first-spike steps within ``tol['first_step']``,
    weights within ``tol['weight_rtol']`` (relative to the weight range)."""
    for pop in ref.spikes:
        cr, cg = ref.counts(pop), got.counts(pop)
        diff = np.abs(cr - cg).max(initial=0)
        assert diff <= tol.get("count", 1), f"{label} {pop!r}: spike counts differ by {diff}"
        fr, fg = _first(ref.raster(pop)), _first(got.raster(pop))
        both = (fr >= 0) & (fg >= 0)
        if both.any():
            d = np.abs(fr[both] - fg[both]).max()
            assert d <= tol.get("first_step", 1), f"{label} {pop!r}: first spikes differ by {d} steps"
    for name in ref.weights:
        if "weight_mean" in tol:  # mean |difference| on existing synapses, relative to [w_min, w_max]
            proj = ref.network.projection(name)
            diff = np.abs(got.weights[name] - ref.weights[name])[proj.mask]
            d = (diff.mean() if diff.size else 0.0) / max(proj.plasticity.w_max - proj.plasticity.w_min, 1e-12)
            assert d <= tol["weight_mean"], f"{label} weights {name!r} differ by {d:.4f} of [w_min, w_max] on mean"
            continue
        span = max(np.ptp(ref.weights[name]), 1e-12)
        d = np.abs(got.weights[name] - ref.weights[name]).max() / span
        assert d <= tol.get("weight_rtol", 0.1), f"{label} weights {name!r} differ by {d:.3f} of their range"


def _first(raster):
    any_ = raster.any(axis=1)
    return np.where(any_, raster.argmax(axis=1), -1)


def assert_level(level, tol, refs, gots, label=""):
    for k, (r, g) in enumerate(zip(refs, gots)):
        if level == "exact":
            assert_exact(r, g, f"{label} run {k}")
        else:
            assert_statistical(r, g, tol, f"{label} run {k}")
