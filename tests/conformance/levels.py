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
    ("lava", "lava", {"precision": "floating"}, "exact", {}, "small"),
    ("lava-fixed", "lava", {"precision": "fixed"}, "exact", {}, "small"),
]

#: id -> settings of the reference a row is compared with (default: the float reference)
REFERENCE_SETTINGS = {
    "lava-fixed": {"precision": "fixed"},  # the reference's Loihi 2 fixed-point mode
}

#: id -> (level, tolerances) for scenarios with a learning run, where they differ from the row's level.
#: Lava's fixed-point learning rounds stochastically with its own random numbers (docs/backends.md).
LEARNING_LEVELS = {
    "lava-fixed": ("statistical", {"count": 2, "first_step": 2, "weight_mean": 0.05}),
}
