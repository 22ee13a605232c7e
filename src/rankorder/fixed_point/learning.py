"""The random numbers of Lava 0.10's bit-approximate learning engine, reproduced.

``LearningConnectionModelBitApproximate`` (``lava/magma/core/model/py/connection.py``, t_epoch = 1) rounds
stochastically with one random number per step shared by every synapse and every neuron of its process:

- trace decay, ``floor(x e^(-1/tau)) + (r < frac)``: ``r`` from ``TraceRandom``'s decay generator,
  ``default_rng(rng_seed)`` for the pre traces and ``default_rng(rng_seed + 2)`` for the post traces
  (``lava/magma/core/learning/random.py``). Each generator draws once when the process is built and is
  advanced twice per step (``recv_traces`` calls ``_update_trace_randoms`` after the pre and after the post
  spikes); the decay of step k (1-based) uses draw 2k.
- the weight update, accumulated in 1/128 of a mantissa step and rounded the same way: ``r`` from
  ``ConnVarRandom()``, built with its default seed 2 whatever the rule's ``rng_seed``, drawn once when built and
  advanced once per step before the update; step k uses draw k.
- impulse addition rounds with ``TraceRandom``'s integer generators (``rng_seed + 1``, ``rng_seed + 3``) only
  a fractional impulse; rankorder's impulses are integers (``rankorder.fixed_point.quantise``), so those
  generators change nothing and are not drawn here.

Every process draws these scalars on every Lava time step it runs, learning or not, and the numbers do not
depend on the process's size: two projections learning in one process or in two draw the same numbers.
"""

from __future__ import annotations

import numpy as np

#: ``ConnVarRandom``'s default seed, which lava-nc 0.10's learning engine never overrides
WEIGHT_ROUNDING_SEED = 2


class LavaLearningRandom:
    """The stochastic-rounding numbers one Lava ``LearningDense`` with ``rng_seed = seed`` uses, step by step."""

    def __init__(self, seed: int):
        seed = int(seed)
        self._pre = np.random.default_rng(seed)
        self._post = np.random.default_rng(seed + 2)
        self._weight = np.random.default_rng(WEIGHT_ROUNDING_SEED)
        for g in (self._pre, self._post, self._weight):
            g.random(1)  # the draw made when the process is built
        self.steps = 0  # Lava time steps advanced

    def step(self) -> tuple[float, float, float]:
        """(pre-trace decay, post-trace decay, weight rounding) numbers of the next time step."""
        self._pre.random(1)
        self._post.random(1)
        self.steps += 1
        return float(self._pre.random(1)[0]), float(self._post.random(1)[0]), float(self._weight.random(1)[0])

    def skip(self, steps: int) -> None:
        """Advance ``steps`` time steps whose numbers are not used (silent steps of the same process)."""
        for _ in range(int(steps)):
            self.step()
