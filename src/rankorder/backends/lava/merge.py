"""Populations of one kind as one LIF process, and the projections that then share their ends as one connection.

A network's spec (``spec.py``) has one entry per population and per projection;
Lava runs every process in a Python process of its own, so a network with a
population per class (the traversal network's ``detect_c``) becomes hundreds of
them. ``plan`` turns that spec into a spec of the same form (``graph.py``) with
fewer, larger entries, and a ``Layout`` that maps them back:

- populations merge when they are of one kind: the same process and neuron
  parameters (biases are per neuron, so they may differ), and the same wiring:
  the same multiset of (other end, delay, sign, weight exponent, learning rule)
  over their incoming and over their outgoing projections. Members sit one
  after another in the merged process, in the spec's order.
- projections merge when they then share (pre process, post process, delay,
  sign, weight exponent, learning rule, learning on), and no two of them feed
  one neuron: every row of a merged matrix holds one projection's weights (and
  zeros), so a neuron's input is the sum of the same terms as before, and in
  fixed point each projection's row is still shifted by ``weight_exp`` alone.
  A learning connection must cover its (post, pre) rectangle whole, since
  ``LearningDense`` updates every entry, and have at most ``LEARNING_POST_MAX``
  post neurons, since Lava's learning engine holds (post, post) arrays; where
  it would not, its populations stay apart.
- a merged static matrix of at least ``sparse_min`` entries, at most a tenth of
  them synapses, is a stock ``Sparse`` (``DelaySparse`` with a delay); learning
  connections and those that carry plastic weights stay ``Dense``.
"""

from __future__ import annotations

import json

import numpy as np
from scipy import sparse as sp

from rankorder.backends.lava.graph import GraphError

#: merged static matrices of at least this many entries, at most SPARSE_DENSITY of them synapses, are Sparse
SPARSE_MIN = 1 << 20
SPARSE_DENSITY = 0.1
#: largest post process of a merged learning connection: lava-nc 0.10's floating-point learning engine
#: evaluates ``y_traces_history[ty, k].diagonal()``, a (post, post) array, every step (``LearningDense``'s worker:
#: 95 MiB at 1,024 post neurons, 161 MiB at 2,048, 445 MiB at 4,096, killed for lack of memory at 19,712)
LEARNING_POST_MAX = 4096


def _sign(w) -> str:
    data = w.data if sp.issparse(w) else np.asarray(w)
    lo, hi = (float(data.min()), float(data.max())) if data.size else (0.0, 0.0)
    return "mixed" if lo < 0 < hi else "inhibitory" if lo < 0 else "excitatory"


def _rule(entry: dict, learning) -> str | None:
    return json.dumps(entry["learning"], sort_keys=True) if entry["name"] in learning else None


def _kind(p: dict) -> tuple:
    return (p["process"], p["du"], p["dv"], p["vth"], p["reset_interval"], p["reset_offset"], p["refractory"])


class Layout:
    """Where each population and projection of the unmerged spec lives in the merged one.

    ``members[group] = [(population, start, size)]``; ``blocks[entry] = [(projection, row0, row1, col0,
    col1)]`` in the entry's (post, pre) matrix; ``group_of[population]``, ``entry_of[projection]``."""

    def __init__(self, members: dict, blocks: dict, sizes: dict):
        self.members, self.blocks, self.sizes = members, blocks, sizes
        self.group_of = {pop: (g, start, size) for g, ms in members.items() for pop, start, size in ms}
        self.entry_of = {proj: (e, r0, r1, c0, c1) for e, bs in blocks.items() for proj, r0, r1, c0, c1 in bs}

    def split(self, group: str, raster: np.ndarray, copies: int) -> dict[str, np.ndarray]:
        """(copies * group size, steps) -> population -> (copies, size, steps)."""
        x = raster.reshape(copies, self.sizes[group], raster.shape[-1])
        return {pop: x[:, start:start + size] for pop, start, size in self.members[group]}

    def join(self, group: str, per_pop: dict[str, np.ndarray], copies: int) -> np.ndarray:
        """population -> (copies * size,) values -> (copies * group size,), members in place."""
        parts = [np.asarray(per_pop[pop]).reshape(copies, size) for pop, _, size in self.members[group]]
        return np.concatenate(parts, axis=1).reshape(-1)


def _groups(spec: dict, learning, apart: set) -> list[list[dict]]:
    """Populations grouped by kind and wiring (``apart``: populations that stay alone)."""
    wiring: dict[str, list] = {p["name"]: [] for p in spec["populations"]}
    for e in spec["projections"]:
        key = (e["delay"], _sign(e["weights"]), e["weight_exp"], _rule(e, learning))
        if e["post"] in wiring:
            wiring[e["post"]].append(("in", "self" if e["pre"] == e["post"] else e["pre"]) + key)
        if e["pre"] in wiring:
            wiring[e["pre"]].append(("out", "self" if e["pre"] == e["post"] else e["post"]) + key)
    groups: dict = {}
    for p in spec["populations"]:
        key = (p["name"],) if p["name"] in apart else (_kind(p), tuple(sorted(wiring[p["name"]])))
        groups.setdefault(key, []).append(p)
    return list(groups.values())


def _group_entry(ps: list[dict]) -> dict:
    if len(ps) == 1:
        return dict(ps[0])
    first = ps[0]
    return dict(first, name=f"{first['name']}+{len(ps) - 1}", size=sum(p["size"] for p in ps),
                bias_mant=np.concatenate([np.broadcast_to(np.asarray(p["bias_mant"]), (p["size"],)) for p in ps]),
                bias_exp=np.concatenate([np.broadcast_to(np.asarray(p["bias_exp"]), (p["size"],)) for p in ps]))


def _rows(w) -> np.ndarray:
    """Rows of a (post, pre) matrix that hold a synapse."""
    return np.diff(w.indptr) > 0 if sp.issparse(w) else np.any(np.asarray(w) != 0, axis=1)


def plan(spec: dict, learning=(), carried=(), sparse_min: int | None = None) -> tuple[dict, Layout, frozenset]:
    """(merged spec, layout, names of the merged entries that learn). ``learning``: the projections that learn in
    this graph; ``carried``: projections whose weights the host sets between runs (they stay Dense)."""
    learning, carried = frozenset(learning), frozenset(carried) | frozenset(learning)
    sparse_min = SPARSE_MIN if sparse_min is None else sparse_min
    apart: set = set()
    while True:
        merged = _plan(spec, learning, sparse_min, carried, apart)
        if isinstance(merged, tuple):
            return merged
        apart |= merged  # a learning connection that would not cover its rectangle: keep its ends apart


def _plan(spec, learning, sparse_min, carried, apart):
    groups = _groups(spec, learning, apart)
    members, sizes, group_of, pops = {}, {}, {}, []
    for ps in groups:
        g = _group_entry(ps)
        pops.append(g)
        start, members[g["name"]] = 0, []
        for p in ps:
            members[g["name"]].append((p["name"], start, p["size"]))
            group_of[p["name"]] = (g["name"], start, p["size"])
            start += p["size"]
        sizes[g["name"]] = start
    for i in spec["inputs"]:
        group_of[i["name"]] = (i["name"], 0, i["size"])
        sizes[i["name"]] = i["size"]
    bins: dict = {}  # key -> [[entries], used rows]
    for e in spec["projections"]:
        pre, post = group_of[e["pre"]][0], group_of[e["post"]][0]
        key = (pre, post, e["delay"], _sign(e["weights"]), e["weight_exp"], _rule(e, learning))
        r0, n = group_of[e["post"]][1], group_of[e["post"]][2]
        rows = np.zeros(sizes[post], bool)
        rows[r0:r0 + n] = True if key[-1] else _rows(e["weights"])
        for b in bins.setdefault(key, []):
            if not (b[1] & rows).any():
                b[0].append(e)
                b[1] |= rows
                break
        else:
            bins[key].append([[e], rows])
    projs, blocks, learns, split = [], {}, set(), set()
    for key, bs in bins.items():
        pre, post, delay, _, weight_exp, rule = key
        for k, (es, _) in enumerate(bs):
            name = es[0]["name"] if len(es) == 1 else f"{es[0]['name']}+{len(es) - 1}"
            shape = (sizes[post], sizes[pre])
            parts = []
            for e in es:
                r0, nr = group_of[e["post"]][1:]
                c0, nc = group_of[e["pre"]][1:]
                parts.append((e["name"], r0, r0 + nr, c0, c0 + nc))
            whole = sum((r1 - r0) * (c1 - c0) for _, r0, r1, c0, c1 in parts) == shape[0] * shape[1]
            if rule is not None and (not whole or len(es) > 1 and shape[0] > LEARNING_POST_MAX):
                split |= {m for g in (pre, post) for m, _, _ in members.get(g, [])}
                continue
            w = _assemble([e["weights"] for e in es], parts, shape)
            dense = rule is not None or any(e["name"] in carried for e in es)
            big = shape[0] * shape[1] >= sparse_min and w.nnz <= SPARSE_DENSITY * shape[0] * shape[1]
            first = es[0]
            entry = dict(first, name=name, pre=pre, post=post, weights=w if big and not dense else w.toarray())
            if rule is not None:
                entry["process"] = "LearningDense"
                learns.add(name)
            elif big and not dense:
                entry["process"] = "Sparse" if delay == 1 else "DelaySparse"
            else:
                entry["process"] = "Dense" if delay == 1 else "DelayDense"
            projs.append(entry)
            blocks[name] = parts
    if split:
        if split - apart:
            return split
        raise GraphError(f"learning connections {sorted(learns)} do not cover their matrices")
    out = dict(spec, populations=pops, projections=projs)
    return out, Layout(members, blocks, sizes), frozenset(learns)


def _assemble(ws: list, parts: list, shape: tuple) -> sp.csr_matrix:
    """One (post, pre) matrix from the projections' blocks."""
    rows, cols, vals = [], [], []
    for w, (_, r0, _, c0, _) in zip(ws, parts):
        m = sp.coo_matrix(w)
        rows.append(m.row + r0)
        cols.append(m.col + c0)
        vals.append(m.data)
    dtype = np.result_type(*[np.asarray(v).dtype for v in vals]) if vals else float
    return sp.csr_matrix((np.concatenate(vals).astype(dtype), (np.concatenate(rows), np.concatenate(cols))),
                         shape=shape)


def identity(spec: dict) -> tuple[dict, Layout]:
    """The unmerged spec and its layout: one process per population and per projection (as Dense, DelayDense,
    LearningDense)."""
    members = {p["name"]: [(p["name"], 0, p["size"])] for p in spec["populations"]}
    sizes = {p["name"]: p["size"] for p in spec["populations"]} | {i["name"]: i["size"] for i in spec["inputs"]}
    blocks = {e["name"]: [(e["name"], 0, sizes[e["post"]], 0, sizes[e["pre"]])] for e in spec["projections"]}
    return spec, Layout(members, blocks, sizes)
