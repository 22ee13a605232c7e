"""Command modules: each file here adds its commands to ``rankorder.cli.app``
(or ``experiment_app``) when imported; ``rankorder.cli`` imports them all."""
