"""Which backend configurations are checked against the reference, and how strictly.

One row per configuration: (id, backend name, compile settings, level,
tolerances, scenario set). ``exact``: same spike set and weights equal to
1e-9 relative. ``statistical``: the tolerances given. ``scenarios``: "all"
in `make test`, or "small" for slow backends (the rest run under
`make test-all`, marked slow).
"""

EXACT_WEIGHT_RTOL = 1e-9

#: PyNN (IF_curr_exp, SpikePairRule) on a dt grid: spikes per neuron within 1, first spikes within 1 step
#: (each PyNN neuron answers one step after the reference's; scenarios in `make test` have at most two
#: populations in a chain). Weights: PyNN's pair rule gives a coincident pre/post pair +A_plus (Brian2) or
#: pairs with the dendritic delay and applies potentiation at the next pre spike only (NEST), where the
#: reference gives A_plus - A_minus: a difference of up to about one A-step per pairing, i.e. up to the
#: weight range in stdp_pairs. Decisions: >= 95 % of traversal test trials equal (tests/backends/test_pynn.py).
#: Measured deviations: docs/backends.md (benchmarks/pynn_deviations.py).
PYNN_TOLERANCES = {"count": 1, "first_step": 1, "weight_rtol": 1.25, "decisions": 0.95}

CONFIGS = [
    # id,      backend,  settings, level,   tolerances, scenarios
    ("numpy", "numpy", {}, "exact", {}, "all"),
    ("pynn-nest", "pynn", {"simulator": "nest"}, "statistical", PYNN_TOLERANCES, "small"),
    ("pynn-brian2", "pynn", {"simulator": "brian2"}, "statistical", PYNN_TOLERANCES, "small"),
]
