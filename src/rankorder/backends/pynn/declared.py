"""What the pynn backend declares: its settings, constructs and conformance rows (NEST and Brian2)."""

import os

from rankorder.backends.declaration import Configuration, Declaration, Deviation, Setting


def cores() -> int:
    """The cores this process may run on (its CPU affinity), the default of ``threads``."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # no affinity call on this platform
        return os.cpu_count() or 1


#: PyNN (IF_curr_exp, SpikePairRule) on a dt grid (docs/backends.md). Spikes per neuron within 1, first
#: spikes within 1 step, plus one step per layer beyond the first (``lag_per_layer``): each PyNN neuron
#: answers one step after the reference's; the first layer's step is taken off when spikes are read back,
#: but a deeper population receives its input one step late per population on the way. That cannot be
#: taken off: it would need delays one step shorter between populations, and delay 1 has no shorter PyNN
#: delay (min_delay = dt). Weights within 0.25 of the reference's range: both
#: simulators pair at the reference's intervals and count a coincident pair as A_plus - A_minus (single
#: pairs match to 1e-6, tests/backends/test_pynn.py); NEST still differs by 0.13 in stdp_pairs.
#: Decisions: >= 95 % of traversal test trials equal (tests/backends/test_pynn.py).
TOLERANCES = {"count": 1, "first_step": 1, "weight": 0.25, "decisions": 0.95}

#: random networks (recurrent loops, delays up to 4, several populations feeding one): outside the
#: tolerances on most seeds (measured, `rankorder conformance --backend pynn`): up to 17 spikes per neuron
#: and 3 steps, learning included; loops add the per-neuron lag up on every turn
RANDOM = Deviation("fail", "the one-step lag of each PyNN neuron adds up through loops and converging paths; "
                           "most random networks leave the tolerances (measured per seed)")

#: the trained traversal network's test: on PyNN a previous-packet spike reaches the detectors one step later,
#: relative to their gate, than in the reference (four neurons on its way from the features, three on the
#: gate's); a previous-packet feature one rank slot before the gated one is then not counted (docs/backends.md,
#: "The trained traversal network"). Measured: the detectors' spikes are those of the reference with every
#: order_c projection one step longer, spike for spike (tests/backends/test_pynn.py); against the reference
#: itself, a detector misses gate spikes (first spike up to a packet late)
TRAINED = Deviation("fail", "on PyNN a previous-packet spike reaches the detectors one step later, relative to "
                            "the gate, than in the reference (4 neurons on its path, 3 on the gate's): a feature "
                            "one rank slot earlier is not counted; the spikes are the reference's with every "
                            "order_c one step longer (docs/backends.md)")

#: the small trained traversal (training and test): paths of different length converge (tick -> hold against
#: coinc -> hold, and the previous-packet path against the gate), so the per-neuron lag changes which inputs
#: coincide; `previous` fires 17 more spikes on NEST. Measured: every population's spikes are those of the reference
#: with every projection out of a population one step longer, spike for spike (tests/backends/test_pynn.py)
SMALL_TRAVERSAL = Deviation("fail", "converging paths of different length (tick -> hold and coinc -> hold; previous "
                                    "and gate -> detect_c): the per-neuron lag changes which inputs coincide; the "
                                    "spikes are the reference's with every projection from a population one step "
                                    "longer (docs/backends.md)")

#: a single population fed by inputs only: the one-step lag is compensated exactly
EXACT_ONE_LAYER = Deviation("exact", "one population fed by inputs only: the reported lag is compensated exactly")

DECLARATION = Declaration(
    name="pynn",
    settings=(Setting("simulator", "str", "nest", ("nest", "brian2"), "PyNN's simulator: pyNN.nest or pyNN.brian2"),
              Setting("threads", "int", cores(), help="NEST's local_num_threads (>= 1; default: the cores this "
                      "process may use); pyNN.brian2 runs one")),
    constructs={"LIF": "IF_curr_exp (translation.py)", "periodic reset": "V cleared on schedule (NEST: du = 1 "
                "or dv = 1 only)", "refractory period": "tau_refrac", "delays": "yes", "inhibitory projections":
                "receptor_type inhibitory", "explicit masks": "FromListConnector", "STDP": "STDPMechanism("
                "SpikePairRule, AdditiveWeightDependence); NEST: w_min = 0", "trials": "back to back in one "
                "simulation", "run-time bias": "i_offset, one per run", "weight history": "no"},
    configurations=(
        Configuration("pynn-nest", {"simulator": "nest"}, "statistical", TOLERANCES, quick="small", lag_per_layer=1,
                      sizes={"quick": (8, 2, 1), "full": (32, 10, 2)},
                      deviations={"single_lif": EXACT_ONE_LAYER, "periodic_reset": EXACT_ONE_LAYER, "random": RANDOM,
                                  "traversal_trained": TRAINED, "traversal_small": SMALL_TRAVERSAL,
                                  "refractory_and_reset": Deviation(
                          "refused", "NEST can clear only the voltage: a reset population needs du = 1 or dv = 1, "
                          "and this scenario's has du = 0, dv = 0.5")}),
        Configuration("pynn-brian2", {"simulator": "brian2"}, "statistical", TOLERANCES, quick="small",
                      lag_per_layer=1, sizes={"quick": None, "full": (16, 2, 2)},
                      deviations={"single_lif": EXACT_ONE_LAYER, "random": RANDOM, "traversal_trained": TRAINED,
                                  "traversal_small": SMALL_TRAVERSAL,
                                  "stdp_pairs": Deviation(
                          "exact", "one layer fed by inputs, and Brian2 pairs at the reference's intervals"),
                          "refractory_and_reset": Deviation(
                              "fail", "a refractory neuron under a constant bias spikes 2 steps late (one is the "
                              "layer lag, the other is not isolated)"),
                          "periodic_reset": Deviation(
                              "fail", "a neuron ramping on its bias between periodic resets fires one step before the "
                              "reference on pyNN.brian2 (measured: 39 of the 43 spikes of both differ, most one "
                              "step early; pyNN.nest is exact here); not isolated")}),
    ),
)
