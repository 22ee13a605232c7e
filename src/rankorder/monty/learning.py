"""A Monty learning module that adds the paper's temporal components to ``EvidenceGraphLM``.

What changes against the stock ``EvidenceGraphLM`` (docs/monty.md lists it per arm):

- training: at the end of every supervised episode (``_update_memory``) the
  sequence of packets the sensor module sent is turned into STDP transition
  weights (:func:`rankorder.algorithm.learn_weights`, the paper's window) and
  added to the weights of the labelled object;
- matching: each new packet is scored against every object's weights with the
  causal alignment (:func:`~rankorder.algorithm.alignment`), whose
  log-likelihood feeds an :class:`~rankorder.algorithm.AdaptiveEvidenceAccumulator`;
  every hypothesis of object ``c`` gets ``alignment_gain * P(c)`` added to its
  present evidence;
- evidence weighting: object ``c``'s ``past_weight`` is the accumulator's
  ``lambda_c`` and its ``present_weight`` ``1 - lambda_c`` (they sum to 1, so
  Monty's update is the paper's leaky average);
- displacement: ``sensed`` keeps Monty's; ``latency`` replaces its length by
  the :class:`~rankorder.algorithm.LatencyDecoder`'s ``v * delta_t`` (one sensor
  step, ``v`` the mean step length measured in training: the paper's uniform
  velocity assumption) along the sensed direction; ``both`` averages the two;
- terminal condition: besides Monty's own, the episode ends in a match on
  object ``c`` once the accumulator gives ``P(c) >= confidence`` after
  ``min_packets`` packets and ``c`` is Monty's most likely object.
"""

from __future__ import annotations

import numpy as np
from tbp.monty.frameworks.experiments.mode import ExperimentMode
from tbp.monty.frameworks.models.evidence_matching.learning_module import EvidenceGraphLM

from rankorder.algorithm import AdaptiveEvidenceAccumulator, LatencyDecoder, alignment, learn_weights
from rankorder.algorithm.scoring import log_likelihood
from rankorder.errors import RankorderError
from rankorder.plasticity import STDP
from rankorder.monty.features import NEURONS, silent_as_nan
from rankorder.monty.sensor import PACKET

DISPLACEMENTS = ("sensed", "latency", "both")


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
        return getattr(self._inner, name)


class RankOrderLM(EvidenceGraphLM):
    def __init__(self, *args, channel: str = "patch", displacement: str = "sensed", alignment_gain: float = 1.0,
                 initial_lambda: float = 0.5, lambda_alpha: float = 0.001, confidence: float = 0.9,
                 min_packets: int = 5, **kwargs) -> None:
        if displacement not in DISPLACEMENTS:
            raise RankorderError(f"displacement must be one of {DISPLACEMENTS}, got {displacement!r}")
        # per-object past/present weights are set before each object's update: one thread
        kwargs["use_multithreading"] = False
        super().__init__(*args, **kwargs)
        self.channel, self.displacement = channel, displacement
        self.alignment_gain, self.confidence, self.min_packets = float(alignment_gain), float(confidence), int(min_packets)
        self.initial_lambda, self.lambda_alpha = float(initial_lambda), float(lambda_alpha)
        self.plasticity = STDP()
        self.stdp_weights: dict[str, np.ndarray] = {}
        self.path_length, self.path_steps = 0.0, 0.0
        self.hypotheses_updater = _DisplacementRewriter(self.hypotheses_updater, self._rewrite_displacement)
        self._displacer = getattr(self.hypotheses_updater, "_hypotheses_displacer", None)
        if self._displacer is None or not hasattr(self._displacer, "past_weight"):
            raise RankorderError("this tbp.monty has no DefaultHypothesesDisplacer with past_weight")
        self._reset_episode()

    # ------------------------------------------------------------ episode state
    def _reset_episode(self) -> None:
        self.objects: list[str] = []
        self.accumulator: AdaptiveEvidenceAccumulator | None = None
        self.previous_packet: np.ndarray | None = None
        self.packets = 0
        self.bonus: dict[str, float] = {}
        self.lambda_trace: list[float] = []

    def reset_stm(self) -> None:
        super().reset_stm()
        if hasattr(self, "stdp_weights"):
            self._reset_episode()

    # ------------------------------------------------------------ training
    def _update_memory(self) -> None:
        feats = self.buffer.get_all_features_on_object().get(self.channel, {})
        locations = np.asarray(self.buffer.get_all_locations_on_object(), dtype=float).reshape(-1, 3)
        super()._update_memory()
        label = self.detected_object
        if label is None or PACKET not in feats:
            return
        times = silent_as_nan(np.asarray(feats[PACKET], dtype=float))
        keep = ~np.all(np.isnan(times), axis=1)
        self.learn_packets(label, times[keep])
        onsets = np.asarray(feats.get("packet_step", []), dtype=float).ravel()
        if len(onsets) == len(locations) and len(onsets) > 1:
            steps = np.diff(onsets)
            ok = np.isfinite(steps) & (steps > 0)
            self.path_length += float(np.linalg.norm(np.diff(locations, axis=0), axis=1)[ok].sum())
            self.path_steps += float(steps[ok].sum())

    def learn_packets(self, label: str, times: np.ndarray) -> None:
        """Add the STDP weights of one episode's packet sequence ``times`` (k, n; NaN silent) to ``label``."""
        n = len(NEURONS)
        w = self.stdp_weights.get(label, np.zeros((n, n)))
        if len(times) >= 2:
            w = learn_weights(times[None], self.plasticity, w)
        self.stdp_weights[label] = w

    @property
    def velocity(self) -> float:
        """Assumed uniform speed, metres per sensor step (mean over training packets)."""
        return self.path_length / self.path_steps if self.path_steps > 0 else 0.0

    # ------------------------------------------------------------ matching
    def _rewrite_displacement(self, d):
        if d is None or self.displacement == "sensed" or self.velocity <= 0:
            return d
        d = np.asarray(d, dtype=float)
        norm = float(np.linalg.norm(d))
        if norm == 0:
            return d
        length = float(LatencyDecoder(self.velocity).decode_displacement(1.0, 0.0)[0])
        decoded = d / norm * length
        return decoded if self.displacement == "latency" else (d + decoded) / 2

    def _update_possible_matches(self, ctx, query):
        self.bonus = {}
        packet = query[0].get(self.channel, {}).get(PACKET) if query and query[0] else None
        if packet is not None:
            self._score_packet(silent_as_nan(np.asarray(packet, dtype=float)))
        super()._update_possible_matches(ctx, query)

    def _score_packet(self, cur: np.ndarray) -> None:
        objects = sorted(self.get_all_known_object_ids())
        if objects != self.objects:
            self.objects = objects
            self.accumulator = AdaptiveEvidenceAccumulator(len(objects), self.initial_lambda, self.lambda_alpha)
        if self.previous_packet is not None and objects:
            n = len(NEURONS)
            weights = np.stack([self.stdp_weights.get(o, np.zeros((n, n))) for o in objects])
            ll = log_likelihood(alignment(self.previous_packet, cur, weights))
            self.accumulator.update(ll)
            best = self.accumulator.best_hypothesis
            self.accumulator.adapt_lambda(best, float(np.clip(1.0 - np.exp(ll[best]), 0.0, 1.0)))
            self.bonus = {o: self.alignment_gain * float(np.exp(ll[i])) for i, o in enumerate(objects)}
            self.lambda_trace.append(float(self.accumulator.lambdas[best]))
            self.packets += 1
        self.previous_packet = cur

    def lambda_for(self, graph_id: str) -> float:
        if self.accumulator is None or graph_id not in self.objects:
            return self.initial_lambda
        return float(self.accumulator.lambdas[self.objects.index(graph_id)])

    def _update_evidence(self, features, displacement, graph_id) -> None:
        lam = self.lambda_for(graph_id)
        self._displacer.past_weight, self._displacer.present_weight = lam, 1.0 - lam
        super()._update_evidence(features, displacement, graph_id)
        extra = self.bonus.get(graph_id, 0.0)
        hyp = self._hypotheses.get(graph_id)
        if extra and hyp is not None and len(hyp.evidence):
            hyp.evidence += (1.0 - lam) * extra

    # ------------------------------------------------------------ terminal condition
    def update_terminal_condition(self):
        state = super().update_terminal_condition()
        if state == "match" or getattr(self, "mode", None) is not ExperimentMode.EVAL or self.accumulator is None:
            return state
        best = self.objects[self.accumulator.best_hypothesis]
        sure = self.accumulator.evidence.max() >= self.confidence and self.packets >= self.min_packets
        if sure and self.current_mlh.get("graph_id") == best:
            self._declare_match(best)
        return self.terminal_state

    def _declare_match(self, graph_id: str) -> None:
        mlh = self.current_mlh
        r_inv = mlh["rotation"].inv()
        euler = np.round(r_inv.as_euler("xyz", degrees=True), 3) % 360
        self.possible_matches = [graph_id]
        self.detected_pose = np.concatenate([mlh["location"], euler, [mlh["scale"]]])
        self.detected_rotation_r = mlh["rotation"]
        self.buffer.add_overall_stats({
            "detected_path": mlh["location"], "detected_location_on_model": mlh["location"],
            "detected_location_rel_body": self.buffer.last_location, "detected_rotation": euler,
            "detected_rotation_quat": r_inv.as_quat(), "detected_scale": 1,
            "rankorder_terminal": True,
        })
        self.set_individual_ts("match")

    # ------------------------------------------------------------ persistence
    def state_dict(self):
        memo = super().state_dict()
        memo["rankorder"] = {"stdp_weights": {k: np.array(v) for k, v in self.stdp_weights.items()},
                             "path_length": self.path_length, "path_steps": self.path_steps}
        return memo

    def load_state_dict(self, memento) -> None:
        extra = memento.get("rankorder", {})
        self.stdp_weights = {k: np.array(v, dtype=float) for k, v in extra.get("stdp_weights", {}).items()}
        self.path_length = float(extra.get("path_length", 0.0))
        self.path_steps = float(extra.get("path_steps", 0.0))
        super().load_state_dict({k: v for k, v in memento.items() if k != "rankorder"})
