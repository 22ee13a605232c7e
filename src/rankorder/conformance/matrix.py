"""The conformance matrix: every scenario under every declared backend configuration, against the reference.

The configurations are the backends' own declarations (``rankorder/backends/<name>/declared.py``); a
cell is one (scenario, configuration): its measured errors, its grade, and the grade the configuration
declares for it. ``rankorder conformance`` prints the matrix; tests/conformance enforces it cell by cell.
"""

from __future__ import annotations

import importlib
import time
from typing import Iterable

from rankorder import backends
from rankorder.backends.declaration import Configuration, Declaration
from rankorder.conformance import grading, scenarios
from rankorder.conformance.cell import Cell
from rankorder.errors import BackendUnavailable, RankorderError

#: seeds of the random networks the command runs (tests/conformance draws its own with hypothesis)
RANDOM_SEEDS = (0, 1, 2, 3)


def declaration(name: str) -> Declaration:
    """A backend's declaration; reading it imports no simulator package."""
    return importlib.import_module(f"rankorder.backends.{name}.declared").DECLARATION


def configurations(names: Iterable[str] | None = None) -> list[tuple[str, Configuration]]:
    """(backend name, configuration) for every declared configuration."""
    return [(n, c) for n in (names or backends.names()) for c in declaration(n).configurations]


def run_all(backend, settings, net, runs):
    compiled = backend.compile(net, **settings)
    return [compiled.run(**r) for r in runs]


def run_cell(backend_name: str, cfg: Configuration, scenario: str, built=None, quick: bool = False) -> Cell:
    """Run one cell. ``built``: the scenario's (network, runs), when already built (random networks). A sized
    scenario runs at the configuration's size: its "quick" one when ``quick`` (`make test`), else its "full" one."""
    size = cfg.sizes["quick" if quick else "full"] if scenario in scenarios.SIZED and built is None else None
    if scenario in scenarios.SIZED and built is None and size is None:
        raise ValueError(f"{cfg.id} declares no quick size of {scenario}")
    net, runs = built if built is not None else scenarios.ALL[scenario](*(size or ()))
    learns = any(r.get("learning") for r in runs)
    declared, tol, reason = cfg.expected(scenario, learns)
    tol = grading.widen_first_step(tol, net, cfg.lag_per_layer)
    cell = Cell(scenario, backend_name, cfg.id, "unavailable", declared, tol, {}, reason, size=size)
    try:
        backend = backends.get(backend_name)
    except BackendUnavailable as e:
        cell.reason = str(e)
        return cell
    why = getattr(backend, "refusal", lambda n, **s: None)(net, **cfg.settings)
    if why:
        cell.grade, cell.reason = "refused", why
        return cell
    for cond, why in cfg.limits.items():
        if grading.CONDITIONS[cond](net, runs, backends.get("numpy")):
            cell.declared, cell.reason = "fail", why
    t0 = time.perf_counter()
    refs = run_all(backends.get("numpy"), cfg.reference, net, runs)
    try:
        gots = run_all(backend, cfg.settings, net, runs)
    except RankorderError as e:  # a construct or run the configuration refuses by name when it meets it
        cell.grade, cell.reason = "refused", str(e)
        return cell
    cell.seconds = time.perf_counter() - t0
    cell.errors = grading.measure(refs, gots)
    cell.grade = grading.grade(cell.errors, tol)
    return cell


def scenario_names(cfg: Configuration, quick: bool) -> list[str]:
    """The scenarios a configuration runs: in quick mode, those `make test` runs (a sized scenario where the
    configuration declares a quick size)."""
    if not quick:
        return list(scenarios.ALL)
    sized = [s for s in scenarios.SIZED if cfg.sizes.get("quick") is not None and cfg.quick != "none"]
    if cfg.quick == "all":
        return [s for s in scenarios.ALL if s not in scenarios.SIZED] + sized
    return list(scenarios.QUICK_SMALL) + sized if cfg.quick == "small" else []


def matrix(quick: bool = False, names: Iterable[str] | None = None, seeds=RANDOM_SEEDS) -> list[Cell]:
    """Every cell; without ``quick``, and when ``names`` is None or holds "nir", also the foreign NIR consumers'
    rows (rankorder.conformance.foreign)."""
    names = None if names is None else list(names)
    cells = []
    backend_names = names if names is None else [n for n in names if n != "nir"]
    for name, cfg in (configurations(backend_names) if backend_names != [] else []):
        for scenario in scenario_names(cfg, quick):
            cells.append(run_cell(name, cfg, scenario, quick=quick))
        if quick and cfg.quick != "all":
            continue
        for seed in seeds[:1] if quick else seeds:
            for plastic in (False, True):
                built = scenarios.random_network(seed, plastic)
                cell = run_cell(name, cfg, "random", built)
                cell.scenario = f"random(seed={seed}, plastic={plastic})"
                cells.append(cell)
    if not quick and (names is None or "nir" in names):
        from rankorder.conformance import foreign

        cells += foreign.cells()
    return cells
