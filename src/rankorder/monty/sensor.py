"""A Monty sensor module that adds the patch's rank-order packet to Monty's message."""

from __future__ import annotations

from tbp.monty.frameworks.models.sensor_modules import CameraSM

from rankorder.monty import features as packet_features

PACKET = "rank_times"
ONSET = "packet_step"


class RankOrderSM(CameraSM):
    """``CameraSM`` whose messages also carry ``rank_times``, the packet of :mod:`rankorder.monty.features`.

    The packet is computed from the features after Monty's sensor noise, so
    both arms see the same noisy patch. ``packet_step`` is the number of
    sensor steps since the episode began: the packet's onset, from which the
    learning module reads inter-packet latency.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._steps = 0

    def reset(self) -> None:
        super().reset()
        self._steps = 0

    def step(self, ctx, observation, motor_only_step: bool = False):
        percept = super().step(ctx, observation, motor_only_step)
        self._steps += 1
        feats = percept.non_morphological_features
        if feats is not None and {"principal_curvatures", "principal_curvatures_log", "hsv"} <= feats.keys():
            x = packet_features.patch_vector(feats["principal_curvatures"], feats["principal_curvatures_log"],
                                             feats["hsv"])
            feats[PACKET] = packet_features.packet(x)
            feats[ONSET] = float(self._steps)
        return percept
