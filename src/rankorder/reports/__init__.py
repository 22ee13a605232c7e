"""Reports of runs: operation counts, energy proxies (profiles as data with sources), figures, rendering.

:mod:`counts` counts a run's operations from its spikes; :mod:`energy` prices
them with hardware profiles (``profiles/*.json``); :mod:`metrics` assembles a
run directory's ``metrics.json``; :mod:`figures` draws; :mod:`render` writes
``REPORT.md`` and ``report.html``. docs/energy.md defines every number.
"""
