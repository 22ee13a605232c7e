"""A Monty learning module that adds the paper's temporal components to ``EvidenceGraphLM``, one switch each.

Each component is off unless its arm turns it on (docs/monty.md lists the arms),
so an arm differs from the one it builds on by exactly one switch:

- ``stdp_evidence``: matching scores each new packet against every object's
  STDP transition weights with the causal alignment
  (:func:`~rankorder.algorithm.alignment`) on per-object Frobenius-normalised
  weights (:func:`~rankorder.algorithm.scoring.normalised_weights`, so an
  object with more or larger weights does not win by size), and every
  hypothesis of object ``c`` gets ``alignment_gain * P(c)`` added to its present
  evidence;
- ``leak``: object ``c``'s ``past_weight`` is its learned ``lambda_c`` and its
  ``present_weight`` ``1 - lambda_c`` (Monty's ``evidence*past + new*present`` is
  then the paper's leaky average); off, they are Monty's 1 and 1;
- ``displacement``: ``sensed`` keeps Monty's; ``latency`` replaces the length of
  every displacement Monty applies to the hypotheses (feature steps and
  location-only steps alike) by the :class:`~rankorder.algorithm.LatencyDecoder`'s
  ``v * delta_t``, with ``delta_t`` the steps since the previous displacement
  (one, as the LM sees every step) and ``v`` the uniform speed estimated from
  the episode's earlier steps, along the sensed direction; a
  hypothesis-testing jump (a sensed step longer than ``jump_factor`` times the
  decoded one) keeps its sensed displacement.

Training is the same for every switch setting (``_update_memory``, the end of
each supervised episode): Monty's graph update, then the episode's packet
sequence adds STDP weights to the labelled object's matrix
(:func:`~rankorder.algorithm.learn_weights`), then the episode is replayed
through an :class:`~rankorder.algorithm.AdaptiveEvidenceAccumulator` over every
object learned so far and the labelled object's lambda adapts after each
packet from the accumulator's prediction error ``1 - E[label]``, the paper's
rule ``lambda += alpha * (0.5 - error)``. Weights and lambdas are saved in the
model's state and loaded at evaluation, where lambda is held fixed.
"""

from __future__ import annotations

import threading

import numpy as np
from tbp.monty.frameworks.models.evidence_matching.learning_module import EvidenceGraphLM

from rankorder.algorithm import AdaptiveEvidenceAccumulator, LatencyDecoder, alignment, learn_weights
from rankorder.algorithm.scoring import log_likelihood, normalised_weights
from rankorder.errors import RankorderError
from rankorder.monty.features import NEURONS, silent_as_nan
from rankorder.monty.sensor import PACKET
from rankorder.plasticity import STDP

DISPLACEMENTS = ("sensed", "latency")
#: Monty updates objects in threads and pickles its modules with their config: the lock lives here
_DECODE_LOCK = threading.Lock()


class _DisplacementRewriter:
    """Monty's hypotheses updater with the LM's displacement rule applied to every displacement."""

    def __init__(self, inner, rewrite):
        self._inner, self._rewrite = inner, rewrite

    def displace_hypotheses(self, hypotheses, displacement, graph_id):
        return self._inner.displace_hypotheses(hypotheses, self._rewrite(displacement), graph_id)

    def __enter__(self):
        self._inner.__enter__()
        return self

    def __exit__(self, *exc):
        return self._inner.__exit__(*exc)

    def __getattr__(self, name):
        if name == "_inner":  # not set yet (unpickling): no recursion through __getattr__
            raise AttributeError(name)
        return getattr(self._inner, name)


class RankOrderLM(EvidenceGraphLM):
    def __init__(self, *args, channel: str = "patch", stdp_evidence: bool = False, leak: bool = False,
                 displacement: str = "sensed", alignment_gain: float = 1.0, initial_lambda: float = 0.5,
                 lambda_alpha: float = 0.01, jump_factor: float = 3.0, **kwargs) -> None:
        if displacement not in DISPLACEMENTS:
            raise RankorderError(f"displacement must be one of {DISPLACEMENTS}, got {displacement!r}")
        if leak:  # per-object past/present weights are set before each object's update: one thread
            kwargs["use_multithreading"] = False
        super().__init__(*args, **kwargs)
        self.channel, self.displacement = channel, displacement
        self.stdp_evidence, self.leak = bool(stdp_evidence), bool(leak)
        self.alignment_gain, self.jump_factor = float(alignment_gain), float(jump_factor)
        self.initial_lambda, self.lambda_alpha = float(initial_lambda), float(lambda_alpha)
        self.plasticity = STDP()
        self.stdp_weights: dict[str, np.ndarray] = {}
        self.lambdas: dict[str, float] = {}
        self.lambda_history: dict[str, list[float]] = {}
        self.sequences: dict[str, list[np.ndarray]] = {}   # every training episode's packets, per object
        self.hypotheses_updater = _DisplacementRewriter(self.hypotheses_updater, self._rewrite_displacement)
        self._displacer = getattr(self.hypotheses_updater, "_hypotheses_displacer", None)
        if leak and (self._displacer is None or not hasattr(self._displacer, "past_weight")):
            raise RankorderError("this tbp.monty has no DefaultHypothesesDisplacer with past_weight")
        self._reset_episode()

    # ------------------------------------------------------------ episode state
    def _reset_episode(self) -> None:
        self.previous_packet: np.ndarray | None = None
        self.bonus: dict[str, float] = {}
        self.step, self.displaced_at = 0, 0
        self.path_length, self.path_steps = 0.0, 0.0
        self.jumps = 0
        self._decoded: tuple[int, np.ndarray] | None = None

    def reset_stm(self) -> None:
        super().reset_stm()
        if hasattr(self, "stdp_weights"):
            self._reset_episode()

    # ------------------------------------------------------------ training
    def _update_memory(self) -> None:
        feats = self.buffer.get_all_features_on_object().get(self.channel, {})
        super()._update_memory()
        label = self.detected_object
        if label is None or PACKET not in feats:
            return
        times = silent_as_nan(np.asarray(feats[PACKET], dtype=float))
        times = times[~np.all(np.isnan(times), axis=1)]
        self.sequences.setdefault(label, []).append(times)
        self.learn_packets(label, times)
        self.learn_lambda(label, times)

    def learn_packets(self, label: str, times: np.ndarray) -> None:
        """Add the STDP weights of one episode's packet sequence ``times`` (k, n; NaN silent) to ``label``."""
        n = len(NEURONS)
        w = self.stdp_weights.get(label, np.zeros((n, n)))
        if len(times) >= 2:
            w = learn_weights(times[None], self.plasticity, w)
        self.stdp_weights[label] = w

    def learn_lambda(self, label: str, times: np.ndarray) -> None:
        """Replay ``times`` through the accumulator; adapt ``label``'s lambda from ``1 - E[label]`` after each pair."""
        objects = sorted(self.stdp_weights)
        c = objects.index(label)
        acc = AdaptiveEvidenceAccumulator(len(objects), self.initial_lambda, self.lambda_alpha)
        acc.lambdas[:] = [self.lambdas.get(o, self.initial_lambda) for o in objects]
        weights = normalised_weights(np.stack([self.stdp_weights[o] for o in objects]))
        history = self.lambda_history.setdefault(label, [])
        for prev, cur in zip(times[:-1], times[1:]):
            acc.update(log_likelihood(alignment(prev, cur, weights)))
            history.append(acc.adapt_lambda(c, float(np.clip(1.0 - acc.evidence[c], 0.0, 1.0))))
        self.lambdas[label] = float(acc.lambdas[c])

    # ------------------------------------------------------------ matching
    def _speed(self) -> float:
        return self.path_length / self.path_steps if self.path_steps > 0 else 0.0

    def matching_step(self, ctx, percepts) -> None:
        self.step += 1   # every step Monty gives the LM, a location-only one included
        super().matching_step(ctx, percepts)

    def _rewrite_displacement(self, d):
        """The latency rule on this step's displacement (``sensed``: unchanged), decided once per step
        (Monty displaces every object's hypotheses with the same vector, one thread per object)."""
        if d is None or self.displacement == "sensed":
            return d
        with _DECODE_LOCK:
            if self._decoded is None or self._decoded[0] != self.step:
                self._decoded = (self.step, self._decode(np.asarray(d, dtype=float)))
            return self._decoded[1]

    def _decode(self, d: np.ndarray) -> np.ndarray:
        norm = float(np.linalg.norm(d))
        gap, self.displaced_at = self.step - self.displaced_at, self.step
        if norm == 0 or not gap > 0:
            return d
        v = self._speed()
        length = float(LatencyDecoder(v).decode_displacement(gap, 0.0)[0]) if v > 0 else norm
        if v > 0 and norm > self.jump_factor * length:  # a jump: the traversal's speed does not apply
            self.jumps += 1
            return d
        self.path_length += norm
        self.path_steps += gap
        return d / norm * length

    def _update_possible_matches(self, ctx, query):
        self.bonus = {}
        msg = query[0].get(self.channel, {}) if query and query[0] else {}
        packet = msg.get(PACKET)
        if packet is not None and self.stdp_evidence:
            self._score_packet(silent_as_nan(np.asarray(packet, dtype=float)))
        super()._update_possible_matches(ctx, query)

    def _score_packet(self, cur: np.ndarray) -> None:
        objects = sorted(o for o in self.get_all_known_object_ids() if o in self.stdp_weights)
        if self.previous_packet is not None and objects:
            weights = normalised_weights(np.stack([self.stdp_weights[o] for o in objects]))
            ll = log_likelihood(alignment(self.previous_packet, cur, weights))
            self.bonus = {o: self.alignment_gain * float(np.exp(ll[i])) for i, o in enumerate(objects)}
        self.previous_packet = cur

    def lambda_for(self, graph_id: str) -> float:
        return self.lambdas.get(graph_id, self.initial_lambda)

    def _update_evidence(self, features, displacement, graph_id) -> None:
        present = 1.0
        if self.leak:
            lam = self.lambda_for(graph_id)
            present = 1.0 - lam
            self._displacer.past_weight, self._displacer.present_weight = lam, present
        super()._update_evidence(features, displacement, graph_id)
        extra = self.bonus.get(graph_id, 0.0)
        hyp = self._hypotheses.get(graph_id)
        if extra and hyp is not None and len(hyp.evidence):
            hyp.evidence += present * extra

    # ------------------------------------------------------------ persistence
    def state_dict(self):
        memo = super().state_dict()
        memo["rankorder"] = {"stdp_weights": {k: np.array(v) for k, v in self.stdp_weights.items()},
                             "lambdas": dict(self.lambdas),
                             "lambda_history": {k: list(v) for k, v in self.lambda_history.items()},
                             "sequences": {k: [np.array(t) for t in v] for k, v in self.sequences.items()}}
        return memo

    def load_state_dict(self, memento) -> None:
        extra = memento.get("rankorder", {})
        self.stdp_weights = {k: np.array(v, dtype=float) for k, v in extra.get("stdp_weights", {}).items()}
        self.lambdas = {k: float(v) for k, v in extra.get("lambdas", {}).items()}
        self.lambda_history = {k: list(v) for k, v in extra.get("lambda_history", {}).items()}
        self.sequences = {k: [np.array(t, dtype=float) for t in v] for k, v in extra.get("sequences", {}).items()}
        super().load_state_dict({k: v for k, v in memento.items() if k != "rankorder"})
