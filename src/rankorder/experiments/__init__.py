"""Tasks and experiments: the paper's three synthetic experiments and, later, its predictions.

``REGISTRY`` maps an experiment's name to its module (``run``, ``table``,
``figure``); the CLI reads it.
"""
