"""Which backend configurations are checked against the reference, and how strictly.

One row per configuration: (id, backend name, compile settings, level,
tolerances, scenario set). ``exact``: same spike set and weights equal to
1e-9 relative. ``statistical``: the tolerances given. ``scenarios``: "all"
in `make test`, or "small" for slow backends (the rest run under
`make test-all`, marked slow).
"""

EXACT_WEIGHT_RTOL = 1e-9

#: PyNN (IF_curr_exp, SpikePairRule) on a dt grid (docs/backends.md). Spikes per neuron within 1, first
#: spikes within 1 step: each PyNN neuron answers one step after the reference's, and the scenarios in
#: `make test` have at most two populations in a chain. Weights, relative to the reference's range: NEST
#: pairs at the reference's intervals (parrot relay, flush spike; single pairs match exactly); stdp_pairs
#: still differs by 0.13 of the range (cause not isolated: NEST clips after each pairing, the reference once
#: per step): 0.25. Brian2's pair rule gives a coincident pre/post pair +A_plus where the reference
#: gives A_plus - A_minus: one A-step per coincident pair, which in stdp_pairs (A_minus 0.12, range 0.16)
#: is 0.76 of the range: 1.0. Decisions: >= 95 % of traversal test trials equal (tests/backends/test_pynn.py).
#: Measured: benchmarks/pynn_deviations.py, quoted in docs/backends.md.
PYNN_NEST_TOLERANCES = {"count": 1, "first_step": 1, "weight_rtol": 0.25, "decisions": 0.95}
PYNN_BRIAN2_TOLERANCES = {"count": 1, "first_step": 1, "weight_rtol": 1.0, "decisions": 0.95}
PYNN_TOLERANCES = PYNN_NEST_TOLERANCES

CONFIGS = [
    # id,      backend,  settings, level,   tolerances, scenarios
    ("numpy", "numpy", {}, "exact", {}, "all"),
    ("pynn-nest", "pynn", {"simulator": "nest"}, "statistical", PYNN_NEST_TOLERANCES, "small"),
    ("pynn-brian2", "pynn", {"simulator": "brian2"}, "statistical", PYNN_BRIAN2_TOLERANCES, "small"),
]
