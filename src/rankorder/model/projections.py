"""Projections between populations; ``plasticity`` (a :class:`rankorder.plasticity.STDP` rule) makes one plastic.

A projection stores its synapses, not a (pre, post) matrix: one weight per
synapse (a single number when one weight fills them all) and, for an
``explicit`` connector, the sorted lists of pre and post indices. The dense
``weights`` and ``mask`` are views built on request, each refused by the
memory budget (:mod:`rankorder.budget`) when it would not fit.
"""

from __future__ import annotations

import dataclasses
from dataclasses import FrozenInstanceError

import numpy as np

from rankorder import _checks as check
from rankorder import budget
from rankorder.errors import RankorderError
from rankorder.model import _connectivity as conn
from rankorder.plasticity import STDP

CONNECTORS = ("one_to_one", "all_to_all", "explicit")
SIGNS = ("excitatory", "inhibitory")


_FIELDS = ("name", "pre", "post", "connector", "delay", "sign", "plasticity", "shape")


class Projection:
    """Synapses from ``pre`` (a population or input) to ``post`` (a population); frozen, compared by value.

    ``connector`` says which synapses exist: ``one_to_one`` (neuron i to
    neuron i), ``all_to_all`` (every pair), ``explicit`` (those listed, as
    ``synapses=(pre indices, post indices)``, or where a boolean (pre, post)
    ``mask`` is true). ``weights`` are magnitudes (>= 0); ``sign`` applies to
    all of them. ``weights`` may be given as:

    - a number: every synapse;
    - ``all_to_all``: a (pre, post) matrix;
    - ``one_to_one``: one weight per neuron, or an (n, n) matrix (its diagonal);
    - ``explicit`` with ``mask``: a (pre, post) matrix, read where the mask is true;
    - ``explicit`` with ``synapses``: one weight per listed synapse.

    ``delay`` is in steps (>= 1): a spike at step k reaches ``post`` at k + delay.
    One step ``k``, after every population's LIF step (docs/semantics.md quotes this block)::

        a_in[k + delay] += sign * W^T s_pre[k]             # W as it is before this step's learning

    ``W`` is the (pre, post) magnitudes (0 where there is no synapse), ``sign``
    +1 (``excitatory``) or -1 (``inhibitory``), ``s_pre[k]`` the pre spikes of
    step ``k`` (0 or 1); the sum over synapses is float64, exact up to rounding.
    ``shape`` is (pre size, post size); a :class:`~rankorder.model.Network`
    fills it in where the weights do not say it (a number, listed synapses).

    :meth:`synapses` gives every connector's synapse list without a dense
    matrix; ``weights``, ``mask`` and ``signed_weights`` are dense (pre, post)
    views, built on first use through the memory budget.

    ``dataclasses.replace(projection, delay=2)`` works as on a dataclass and
    keeps the synapses; given ``weights`` (a number, one per synapse, or a
    dense matrix read at the synapses), it keeps the synapses and replaces
    the weights.
    """

    __slots__ = _FIELDS + ("_pre", "_post", "_w", "_dense")

    def __init__(self, name: str, pre: str, post: str, connector: str, weights=None, delay: int = 1,
                 sign: str = "excitatory", plasticity: STDP | None = None, mask=None,
                 shape: tuple[int, int] | None = None, *, synapses=None, _stored=None):
        what = f"projection {name!r}"
        check.name(name, "projection")
        if _stored is not None:  # a copy (dataclasses.replace, pickle): its synapses, unless others are given
            stored_w, listed = _stored
            if connector == "explicit" and mask is None and synapses is None:
                synapses = listed
            weights = conn.kept_synapses(stored_w if weights is None else weights, connector, shape,
                                         synapses if mask is None else None, what)
        elif weights is None:
            raise RankorderError(f"{what}: weights are required (a number, or the connector's array)")
        if connector not in CONNECTORS:
            raise RankorderError(f"{what}: connector must be one of {CONNECTORS}, got {connector!r}")
        if sign not in SIGNS:
            raise RankorderError(f"{what}: sign must be one of {SIGNS}, got {sign!r}")
        delay = check.integer(delay, f"{what}: delay", 1)
        if plasticity is not None and not isinstance(plasticity, STDP):
            raise RankorderError(f"{what}: plasticity must be an STDP rule, got {type(plasticity).__name__}")
        if plasticity is not None and sign != "excitatory":
            raise RankorderError(f"{what}: plasticity is only supported on excitatory projections")
        shape = None if shape is None else conn.shape_of(shape, what)
        pre_i = post_i = None
        if connector != "explicit":
            if mask is not None or synapses is not None:
                raise RankorderError(f"{what}: mask and synapses are only for connector 'explicit', "
                                     f"got connector {connector!r}")
            read = conn.one_to_one if connector == "one_to_one" else conn.all_to_all
            shape, w = read(weights, shape, what)
        elif mask is not None and synapses is not None:
            raise RankorderError(f"{what}: give an explicit connector a mask or synapses, not both")
        elif mask is not None:
            shape, pre_i, post_i, w = conn.from_mask(weights, mask, shape, what)
        elif synapses is not None:
            pre_i, post_i, w = conn.from_lists(weights, synapses, what)
            if shape is not None:
                conn.in_range(pre_i, post_i, shape, what)
        else:
            raise RankorderError(f"{what}: an explicit connector needs a mask or synapses")
        conn.values(w, what, plasticity)
        for f, v in zip(_FIELDS, (name, pre, post, connector, delay, sign, plasticity, shape)):
            object.__setattr__(self, f, v)
        for f, v in (("_pre", pre_i), ("_post", post_i), ("_w", w), ("_dense", {})):
            object.__setattr__(self, f, v)

    # immutability, copies ------------------------------------------------------------------------------
    def __setattr__(self, key, value):
        raise FrozenInstanceError(f"cannot assign to field {key!r}")

    def __delattr__(self, key):
        raise FrozenInstanceError(f"cannot delete field {key!r}")

    def __reduce__(self):
        return (_copy, (self.name, self.pre, self.post, self.connector, self.delay, self.sign, self.plasticity,
                        self.shape, self._stored))

    @property
    def _stored(self) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """(weights as stored, the listed (pre, post) indices or None): what a copy keeps."""
        return self._w, None if self._pre is None else (self._pre, self._post)

    def placed(self, shape: tuple[int, int]) -> "Projection":
        """This projection, whose weights did not say its shape, given its (pre size, post size)."""
        return self if self.shape == tuple(shape) else dataclasses.replace(self, shape=tuple(shape))

    def with_weights(self, weights) -> "Projection":
        """The same synapses with other weights: a number, one per synapse (in :meth:`synapses` order), or a
        dense (pre, post) matrix read at the synapses."""
        self._placed_or_refuse()
        return dataclasses.replace(self, weights=weights)

    # the synapses ------------------------------------------------------------------------------------------
    def _placed_or_refuse(self) -> tuple[int, int]:
        if self.shape is None:
            raise RankorderError(f"projection {self.name!r}: its shape is known once it is in a Network")
        return self.shape

    @property
    def n_synapses(self) -> int:
        n_pre, n_post = self._placed_or_refuse()
        if self.connector == "explicit":
            return int(self._pre.size)
        return n_pre if self.connector == "one_to_one" else n_pre * n_post

    @property
    def synapse_weights(self) -> np.ndarray:
        """The stored magnitudes, read-only: one per synapse in :meth:`synapses` order, or a 0-d array when one
        number fills them all (nothing is allocated)."""
        return self._w

    def synapses(self, signed: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(pre, post, weight)``: one entry per synapse, sorted by pre index, then post index (the order
        of ``np.nonzero(mask)``); int64, int64, float64, read-only. Weights are magnitudes unless ``signed``."""
        n_pre, n_post = self._placed_or_refuse()
        n = self.n_synapses
        if self.connector == "explicit":
            pre, post = self._pre, self._post
        else:
            budget.check(f"projection {self.name!r}: the synapse list of {n:,} synapses", 16 * n)
            if self.connector == "one_to_one":
                pre = post = conn.frozen(np.arange(n, dtype=np.int64))
            else:
                pre = conn.frozen(np.repeat(np.arange(n_pre, dtype=np.int64), n_post))
                post = conn.frozen(np.tile(np.arange(n_post, dtype=np.int64), n_pre))
        w = np.broadcast_to(self._w, (n,))  # read-only
        if signed and self.sign == "inhibitory":
            w = conn.frozen(-w)
        return pre, post, w

    def fan_in(self) -> np.ndarray:
        """Synapses onto each post neuron (int64, one per post neuron), without a dense matrix."""
        n_pre, n_post = self._placed_or_refuse()
        if self.connector == "explicit":
            return np.bincount(self._post, minlength=n_post)
        return np.full(n_post, n_pre if self.connector == "all_to_all" else 1, dtype=np.int64)

    def fan_out(self) -> np.ndarray:
        """Synapses from each pre neuron (int64, one per pre neuron), without a dense matrix."""
        n_pre, n_post = self._placed_or_refuse()
        if self.connector == "explicit":
            return np.bincount(self._pre, minlength=n_pre)
        return np.full(n_pre, n_post if self.connector == "all_to_all" else 1, dtype=np.int64)

    # dense views ------------------------------------------------------------------------------------------
    def _dense_view(self, kind: str) -> np.ndarray:
        """The (pre, post) ``weights`` (0 where there is no synapse) or ``mask``, built once, through the budget."""
        view = self._dense.get(kind)
        if view is not None:
            return view
        n_pre, n_post = self._placed_or_refuse()
        if kind == "weights" and self.connector == "all_to_all" and self._w.ndim == 1:
            view = self._w.reshape(n_pre, n_post)  # stored row by row: a view, nothing allocated
        else:
            dtype = float if kind == "weights" else bool
            budget.check(f"projection {self.name!r}: a dense {kind} matrix of {n_pre:,} x {n_post:,}",
                         n_pre * n_post * np.dtype(dtype).itemsize)
            if self.connector == "all_to_all":
                view = np.full((n_pre, n_post), float(self._w) if kind == "weights" else True, dtype=dtype)
            else:
                view = np.zeros((n_pre, n_post), dtype=dtype)
                pre, post, w = self.synapses()
                view[pre, post] = w if kind == "weights" else True
            view.setflags(write=False)
        self._dense[kind] = view
        return view

    @property
    def weights(self) -> np.ndarray:
        """Dense (pre, post) magnitudes, 0 where there is no synapse (built on first use, through the budget)."""
        return self._dense_view("weights")

    @property
    def mask(self) -> np.ndarray:
        """Dense (pre, post) booleans: where a synapse exists (built on first use, through the budget)."""
        return self._dense_view("mask")

    @property
    def signed_weights(self) -> np.ndarray:
        return self.weights if self.sign == "excitatory" else -self.weights

    # value semantics -------------------------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if type(other) is not Projection:
            return False
        if any(getattr(self, f) != getattr(other, f) for f in _FIELDS):
            return False
        for a, b in ((self._pre, other._pre), (self._post, other._post)):
            if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
                return False
        n = np.broadcast_shapes(self._w.shape, other._w.shape)
        return np.array_equal(np.broadcast_to(self._w, n), np.broadcast_to(other._w, n))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        n = self.n_synapses if self.shape is not None else "?"
        return (f"Projection(name={self.name!r}, pre={self.pre!r}, post={self.post!r}, connector={self.connector!r}, "
                f"shape={self.shape}, synapses={n}, delay={self.delay}, sign={self.sign!r}, "
                f"plasticity={self.plasticity!r})")


def _copy(name, pre, post, connector, delay, sign, plasticity, shape, stored) -> Projection:
    return Projection(name, pre, post, connector, None, delay, sign, plasticity, shape=shape, _stored=stored)


@dataclasses.dataclass(frozen=True)
class _Fields:
    """Projection's fields as ``dataclasses`` sees them (``replace``, ``fields``): the stored synapses, never
    the dense views."""

    #: identifier (letters, digits, ``_``, ``-``), unique among projections
    name: str
    #: the population or input it sends from
    pre: str
    #: the population it sends to (inputs only send)
    post: str
    #: ``one_to_one``, ``all_to_all`` or ``explicit`` (which synapses exist, docs/semantics.md "Connectors")
    connector: str
    #: steps from a pre spike to its arrival at ``post``, integer >= 1
    delay: int
    #: ``excitatory`` (+1) or ``inhibitory`` (-1), for all its synapses
    sign: str
    #: an ``STDP`` rule (excitatory projections only), or None
    plasticity: STDP | None
    #: (pre size, post size), integers >= 1, filled in by the Network
    shape: tuple[int, int] | None
    #: the synapses as stored: weight magnitudes (weight unit, finite, >= 0, float64; one per synapse, or one
    #: for all) and, for ``explicit``, the (pre, post) int64 index lists sorted by pre then post
    _stored: tuple


Projection.__dataclass_fields__ = _Fields.__dataclass_fields__  # type: ignore[attr-defined]
