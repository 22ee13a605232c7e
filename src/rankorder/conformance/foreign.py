"""Conformance rows of the foreign NIR consumers (rankorder.deploy.nir.declared): the trained traversal network's
inference graph run whole on each, against the reference, per population as each row declares.

``traversal_inference``: the traversal experiment's network (3 features, 2 objects) trained on the reference
(10 traversals per object, seed 4), its 20 test traversals (one trial each) exported with the consumer's
profile and run by the consumer. A row's grade is ``exact`` when every spike is equal, ``within`` when every
claim of the row holds (its ``exact`` populations equal, its ``first_spike`` populations with no reference
spike missing and every first spike equal, its decisions equal on exactly the declared number of trials),
``fail`` otherwise; the row holds when its grade is its level.
"""

from __future__ import annotations

import time

import numpy as np

from rankorder.conformance import grading
from rankorder.conformance.cell import Cell
from rankorder.conformance.scenarios import trained_example
from rankorder.errors import BackendUnavailable
from rankorder.traversal import test_stimulus

SCENARIO = "traversal_inference"


def traversal_inference():
    """(network, steps, stimulus): the trained traversal network and its test traversals."""
    net, test_x, _ = trained_example(train=10, test=10, seed=4)
    stim, steps = test_stimulus(net, test_x)
    return net, steps, stim


def claims(row, ref, got) -> dict:
    """What the row declares, measured: {claim: holds}, and the errors of grading.measure."""
    err = grading.measure([ref], [got])
    pops = list(ref.spikes) if row.exact == "all" else list(row.exact)
    out = {f"exact:{p}": err["spikes_by_population"][p] == [0, 0] for p in pops}
    for p in row.first_spike:
        out[f"no missing spike:{p}"] = err["spikes_by_population"][p][0] == 0
        out[f"first spikes:{p}"] = bool(np.array_equal(grading.first_spike_steps(ref.raster(p)),
                                                       grading.first_spike_steps(got.raster(p))))
    equal = int((ref.decisions() == got.decisions()).sum())
    err["decisions_equal"] = [equal, ref.trials]
    if row.decisions is not None:
        out["decisions"] = [equal, ref.trials] == list(row.decisions)
    return {"claims": out, "errors": err}


def grade(row, ref, got) -> tuple[str, dict]:
    measured = claims(row, ref, got)
    if measured["errors"]["spikes_differ"] == 0 and measured["errors"]["weights_equal"]:
        return "exact", measured
    return ("within" if row.level == "within" and all(measured["claims"].values()) else "fail"), measured


def cell(row, built=None) -> Cell:
    """The row's cell on ``traversal_inference`` (``built``: its (network, steps, stimulus), when at hand)."""
    from rankorder.backends.numpy import BACKEND as REFERENCE
    from rankorder.deploy.nir import consumers

    row_cell = Cell(SCENARIO, "nir", row.id, "unavailable", row.level, row.to_json(), {}, row.reason)
    try:
        consumers.interpreter(row.consumer)
    except BackendUnavailable as e:
        row_cell.reason = str(e)
        return row_cell
    net, steps, stim = built if built is not None else traversal_inference()
    t0 = time.perf_counter()
    ref = REFERENCE.compile(net).run(steps, stim)
    got = consumers.result(net, row.consumer, steps, stim)
    row_cell.seconds = time.perf_counter() - t0
    row_cell.grade, measured = grade(row, ref, got)
    row_cell.errors = {**measured["errors"], "claims": measured["claims"]}
    return row_cell


def cells() -> list[Cell]:
    from rankorder.deploy.nir.declared import ROWS

    built = traversal_inference()
    return [cell(r, built) for r in ROWS]
