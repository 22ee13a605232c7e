"""Test-wide settings: hypothesis examples are judged by their assertions, not by wall time
(a loaded 2-core machine can make one example slow)."""

from hypothesis import settings

settings.register_profile("rankorder", deadline=None)
settings.load_profile("rankorder")
