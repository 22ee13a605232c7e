"""The paper's reported numbers (Bose 2026, Section 6), kept as data beside ours."""

TRAVERSAL = {
    "temporal_accuracy": 1.000,
    "dense_accuracy": 0.512,
    "per_object": {"A (S-C-E)": {"temporal": 1.000, "dense": 0.525},
                   "B (E-C-S)": {"temporal": 1.000, "dense": 0.500}},
}

NOISE = [  # (sigma, temporal, dense), Table 3
    (0.00, 1.000, 0.500),
    (0.05, 1.000, 0.545),
    (0.10, 1.000, 0.540),
    (0.20, 0.990, 0.500),
    (0.35, 0.902, 0.470),
    (0.50, 0.792, 0.480),
]

LAMBDA = {"uniform": 0.30, "moderate": 0.60, "complex": 0.87}  # Table 4
