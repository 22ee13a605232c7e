"""The plasticity rule: pair-based STDP, shared by the network model and the paper's algorithm.

A projection's ``plasticity`` is an :class:`STDP` rule (docs/semantics.md); the
algorithm's ``stdp_window``/``learn_weights`` take the same rule and use its
window only (the paper's rule has no weight bound).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rankorder import _checks as check
from rankorder.errors import RankorderError


@dataclass(frozen=True)
class STDP:
    """Pair-based, all-to-all, additive STDP with hard bounds (docs/semantics.md).

    Times in seconds; the window is ``A_plus * exp(-dt / tau_plus)`` for
    pre-before-post and ``-A_minus * exp(dt / tau_minus)`` for post-before-pre.

    One step ``k`` of a plastic projection with learning on, after every
    projection has sent its step-``k`` spikes (Lava's ``LearningDense`` with a
    ``Loihi2FLearningRule``, ``floating_pt``, ``t_epoch = 1``; docs/semantics.md
    quotes this block)::

        x = x * exp(-dt / tau_plus)  + s_pre[k]            # pre trace, impulse 1
        y = y * exp(-dt / tau_minus) + s_post[k]           # post trace, impulse 1
        W += A_plus * outer(x, s_post[k]) - A_minus * outer(s_pre[k], y)
        W = clip(W, w_min, w_max)      on existing synapses; absent ones stay 0

    Traces are updated before the weights, so each pairing sees the trace
    including this step's spikes; a run starts with ``x = y = 0``. The decays
    ``exp(-dt / tau)`` are computed once (:meth:`trace_decay`); every value
    is float64.
    """

    #: weight added per pre-before-post pairing at age 0, weight unit, >= 0; float64
    A_plus: float = 0.01
    #: weight taken per post-before-pre pairing at age 0, weight unit, >= 0; float64
    A_minus: float = 0.01
    #: time constant of the pre trace ``x``, seconds, > 0; float64
    tau_plus: float = 0.020
    #: time constant of the post trace ``y``, seconds, > 0; float64
    tau_minus: float = 0.020
    #: lower bound of every weight, weight unit, >= 0; float64
    w_min: float = 0.0
    #: upper bound of every weight, weight unit, >= w_min; float64
    w_max: float = 1.0

    def __post_init__(self) -> None:
        for f in ("A_plus", "A_minus"):
            object.__setattr__(self, f, check.real(getattr(self, f), f"STDP {f}", 0.0))
        for f in ("tau_plus", "tau_minus"):
            object.__setattr__(self, f, check.positive(getattr(self, f), f"STDP {f}"))
        object.__setattr__(self, "w_min", check.real(self.w_min, "STDP w_min", 0.0))
        object.__setattr__(self, "w_max", check.real(self.w_max, "STDP w_max"))
        if self.w_max < self.w_min:
            raise RankorderError(f"STDP w_max ({self.w_max}) must be >= w_min ({self.w_min})")

    def trace_decay(self, dt: float) -> tuple[float, float]:
        """Per-step decay factors of the pre (tau_plus) and post (tau_minus) traces."""
        return math.exp(-dt / self.tau_plus), math.exp(-dt / self.tau_minus)
