"""The paper's model as a spiking network: order detectors learn, by STDP, which features follow which.

See docs/network.md for the equations and the step arithmetic. No part of the
network knows when contacts arrive: every contact's packet marks its own
onset (its first spike), and the previous packet is held until the next
packet's onset releases it. In short (K = rank slots of a packet):

- ``contacts`` (latency input) -> ``features`` (relay): packet t's spikes.
- ``features`` -> ``onset`` (one neuron; every feature spike blocks it for
  the K - 1 steps after): fires once per packet, at its first spike, and
  starts ``tick``, K relays that fire 0 .. K-1 steps later: a clock
  *of that packet* (time since its onset). ``echo`` delays the features by
  the same number of neurons.
- ``features`` x ``tick`` -> ``coinc`` (i, d): feature i fired d steps after
  its packet's onset; ``coinc`` sets ``hold`` (i, d), a latch that does not
  leak (``dv = 0``).
- the next packet's ``tick`` (d) releases every ``hold`` (*, d) that is set:
  ``hold`` -> ``previous`` replays packet t-1 on top of packet t with its
  rank times, however long the interval was. ``forget`` (an input: the end of
  a traversal) releases every latch with ``previous`` muted, so that the next
  traversal of a learning run starts with no packet held.
- ``previous`` -> ``detect_c`` (plastic, all-to-all, STDP): detector (j, l)
  integrates the weights of the previous-packet spikes that arrived before
  feature j's gate; ``features`` -> ``detect_c`` gate (+g_l, delay 4) and
  cancel (-g_l, delay 5): detector (j, l) fires iff the causal sum exceeds
  (l + 1/2) delta. At the end of the packet, ``flush`` makes every detector
  fire once (clearing it); ``flush`` -> ``accumulator`` subtracts those spikes.
- ``detect_c`` -> ``accumulator`` neuron c; a ``readout`` ramp after the last
  contact makes the accumulator with most detector spikes fire first
  (decision rule ``first_spike``, ties to the lowest class).

Training a class (``teacher_bias``): the ``teach`` relays (one per feature,
shared by all classes; ``shared_teacher=False``: one per class and feature)
make its detectors fire at every gate, the other classes' detectors are
silenced, ``flush`` is off, STDP on.

The package's modules: ``parameters`` (:class:`TraversalParams`, the names of
the class-dependent parts, the metadata written and read back), ``network``
(the populations and projections), ``stimuli`` (onsets, training and test
trials), ``training`` (the teacher's biases, training class by class and the
test batch).
"""

from rankorder.traversal.network import population_sizes, traversal_network, with_leaking_latches
from rankorder.traversal.parameters import TraversalParams, detector, params_of, plastic
from rankorder.traversal.stimuli import check_onsets, jittered_onsets, test_stimulus, training_stimulus
from rankorder.traversal.training import teacher_bias, train, train_and_test

__all__ = ["TraversalParams", "check_onsets", "detector", "jittered_onsets", "params_of", "plastic",
           "population_sizes", "teacher_bias", "test_stimulus", "train", "train_and_test", "training_stimulus",
           "traversal_network", "with_leaking_latches"]
