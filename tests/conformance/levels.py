"""Which backend configurations are checked against the reference, and how strictly.

One row per configuration: (id, backend name, compile settings, level,
tolerances, scenario set). ``exact``: same spike set and weights equal to
1e-9 relative. ``statistical``: the tolerances given. ``scenarios``: "all"
in `make test`, or "small" for slow backends (the rest run under
`make test-all`, marked slow).
"""

EXACT_WEIGHT_RTOL = 1e-9

CONFIGS = [
    # id,      backend,  settings, level,   tolerances, scenarios
    ("numpy", "numpy", {}, "exact", {}, "all"),
    ("brian2-numpy", "brian2", {"target": "numpy"}, "exact", {}, "all"),
    ("brian2-cython", "brian2", {"target": "cython"}, "exact", {}, "small"),
    ("brian2-cpp_standalone", "brian2", {"target": "cpp_standalone"}, "exact", {}, "small"),
]
