"""The one mapping between the discrete CUBA LIF of docs/semantics.md and NIR 1.0's continuous CubaLIF.

NIR's CubaLIF (``nir/ir/neuron.py``)::

    tau_syn dI/dt = -I + w_in x          tau_mem dv/dt = (v_leak - v) + r I

discretised by forward Euler on a step ``dt`` (NIR's own reference and spyx's
``from_nir``: ``alpha = 1 - dt / tau_syn``, ``beta = 1 - dt / tau_mem``,
incoming weights times ``w_in dt / tau_syn``), current first::

    I[k] = (1 - dt/tau_syn) I[k-1] + (dt/tau_syn) w_in x[k]
    v[k] = (1 - dt/tau_mem) v[k-1] + (dt/tau_mem) (r I[k] + v_leak)

which is the reference's ``u[k] = (1 - du) u[k-1] + a_in[k]``,
``v[k] = (1 - dv) v[k-1] + u[k] + bias`` exactly when (TABLE)::

    tau_syn = dt / du    w_in = 1 / du    tau_mem = dt / dv    r = 1 / dv    v_leak = bias / dv

``TABLE`` is executable: each :class:`Row` holds the function each way, and
:func:`encode_lif` (export) and :func:`decode_lif` (import) are nothing but
its rows in order. ``d = 0`` (no decay) has no finite time constant: it is
written as ``d = NO_DECAY`` (1e-9 per step; float32 rounds ``1 - 1e-9`` to 1)
and read back as 0. Reading a foreign graph, ``w_in dt / tau_syn`` and
``r dt / tau_mem`` need not be 1: their product is folded into the incoming
weights (our model has no input gain). A NIR ``LIF`` node is read as a
CubaLIF whose current lasts one step (``tau_syn = dt``, ``w_in = 1``).
"""

from __future__ import annotations

import functools
import math
import operator
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from rankorder.errors import RankorderError

NO_DECAY = 1e-9

Fields = Mapping[str, np.ndarray]  # a CubaLIF's fields, one value per neuron, time constants in seconds


def nonzero_decay(d: float) -> float:
    """The decay per step as NIR gets it: ``d``, or ``NO_DECAY`` where ``d = 0`` has no finite time constant."""
    return max(float(d), NO_DECAY)


def decay_of(tau: np.ndarray, dt: float) -> float:
    """A (checked, one per population) time constant in seconds -> the decay per step ``dt / tau``; 0 for an
    infinite one or one of ``NO_DECAY``, at most 1."""
    t = float(tau[0])
    if math.isinf(t):
        return 0.0
    d = min(dt / t, 1.0)
    return 0.0 if d <= NO_DECAY * (1 + 1e-6) else d


@dataclass(frozen=True)
class Row:
    """One row of the table: a model field, the CubaLIF fields it becomes, the function each way and the rule in
    words (``how``: written to nir.json and docs/deploy.md).

    ``to_nir(population, dt)``: a population (``du``, ``dv``, ``vth``, ``bias``) -> this row's NIR fields, one
    value per neuron. ``from_nir(fields, dt, name)``: a node's NIR fields (all of them, checked by
    :func:`read_fields`) -> this row's model values; the ``du`` and ``dv`` rows also give their factors of the
    input gain (``gain``), 1 for a graph written here.
    """

    model: str
    nir: tuple[str, ...]
    to_nir: Callable[[object, float], dict[str, np.ndarray]]
    from_nir: Callable[[Fields, float, str], dict]
    how: str


def _per_neuron(p, x: float) -> np.ndarray:
    return np.full(p.bias.size, x)


def _decay_row(decay: str, tau: str, gain: str, how: str) -> Row:
    """The row of a decay per step ``decay`` (``du`` or ``dv``): NIR's time constant ``tau = dt / decay`` and input
    gain factor ``gain = 1 / decay`` (``decay = 0``: ``NO_DECAY``)."""

    def to_nir(p, dt: float) -> dict[str, np.ndarray]:
        steps = 1.0 / nonzero_decay(getattr(p, decay))
        return {tau: _per_neuron(p, steps) * dt, gain: _per_neuron(p, steps)}

    def from_nir(f: Fields, dt: float, name: str) -> dict:
        d = decay_of(f[tau], dt)
        return {decay: d, "gain": (f[gain], nonzero_decay(d))}

    return Row(decay, (tau, gain), to_nir, from_nir, how)


def _from_reset(f: Fields, dt: float, name: str) -> dict:
    v_reset = f["v_reset"]
    if np.any(v_reset != 0):
        raise RankorderError(f"NIR node {name!r}: v_reset must be 0 (the reference resets to 0), got "
                             f"{v_reset[v_reset != 0][0]}")
    return {}


#: model parameter -> NIR CubaLIF fields, both ways (documented in docs/deploy.md)
TABLE = (
    _decay_row("du", "tau_syn", "w_in", "tau_syn = dt / du, w_in = 1 / du (du = 0: NO_DECAY)"),
    _decay_row("dv", "tau_mem", "r", "tau_mem = dt / dv, r = 1 / dv (dv = 0: NO_DECAY)"),
    Row("bias", ("v_leak",),
        lambda p, dt: dict(v_leak=np.asarray(p.bias, float) / nonzero_decay(p.dv)),
        lambda f, dt, name: dict(bias=f["v_leak"] * nonzero_decay(decay_of(f["tau_mem"], dt))),
        "v_leak = bias / dv (per neuron)"),
    Row("vth", ("v_threshold",),
        lambda p, dt: dict(v_threshold=_per_neuron(p, float(p.vth))),
        lambda f, dt, name: dict(vth=float(f["v_threshold"][0])),
        "v_threshold = vth"),
    Row("reset to 0", ("v_reset",), lambda p, dt: dict(v_reset=np.zeros(p.bias.size)), _from_reset, "v_reset = 0"),
)


def encode_lif(population, dt: float) -> dict[str, np.ndarray]:
    """A population (``du``, ``dv``, ``vth``, ``bias``) -> the CubaLIF fields, time constants in seconds: the
    table's forward functions, row by row."""
    fields: dict[str, np.ndarray] = {}
    for row in TABLE:
        fields.update(row.to_nir(population, dt))
    return fields


def _field(node, name: str, key: str, n: int | None) -> np.ndarray:
    val = getattr(node, key, None)
    if val is None:
        raise RankorderError(f"NIR node {name!r}: no {key}")
    try:
        a = np.atleast_1d(np.asarray(val, dtype=float)).reshape(-1)
    except (TypeError, ValueError):
        raise RankorderError(f"NIR node {name!r}: {key} is not numeric, got {type(val).__name__}") from None
    if n is not None and a.size not in (1, n):
        raise RankorderError(f"NIR node {name!r}: {key} has {a.size} values, the node has {n} neurons")
    if not np.all(np.isfinite(a)) and key not in ("tau_syn", "tau_mem", "tau"):
        raise RankorderError(f"NIR node {name!r}: {key} must be finite, got {a[~np.isfinite(a)][0]}")
    return np.broadcast_to(a, (n if n is not None else a.size,)).astype(float)


def _optional(node, name: str, key: str, n: int, default: float) -> np.ndarray:
    return _field(node, name, key, n) if getattr(node, key, None) is not None else np.full(n, default)


def _time_constant(node, name: str, key: str, n: int, dt: float) -> np.ndarray:
    """The node's time constant ``key`` in seconds, checked: > 0, one value per population, not shorter than dt."""
    tau = _field(node, name, key, n)
    if np.any(np.isnan(tau)) or np.any(tau <= 0):
        bad = tau[np.isnan(tau) | (tau <= 0)][0]
        raise RankorderError(f"NIR node {name!r}: {key} must be > 0 s, got {bad}")
    if np.any(tau != tau[0]):
        raise RankorderError(f"NIR node {name!r}: per-neuron {key} is not representable (one value per population)")
    t = float(tau[0])
    if not math.isinf(t) and dt / t > 1.0 + 1e-9:
        raise RankorderError(f"NIR node {name!r}: {key} = {t} s is shorter than the step dt = {dt} s (forward Euler "
                             f"would overshoot)")
    return tau


def read_fields(node, name: str, dt: float, cuba: bool) -> dict[str, np.ndarray]:
    """A NIR CubaLIF (cuba) or LIF node's fields as a CubaLIF's, checked, one value per neuron (an absent optional
    field at its NIR default). A LIF node is a CubaLIF whose current lasts one step: ``tau_syn = dt``, ``w_in = 1``."""
    vth = _field(node, name, "v_threshold", None)
    n = vth.size
    if np.any(vth != vth[0]):
        raise RankorderError(f"NIR node {name!r}: per-neuron thresholds are not representable")
    fields = dict(v_threshold=vth, v_reset=_optional(node, name, "v_reset", n, 0.0))
    if cuba:
        fields["tau_syn"] = _time_constant(node, name, "tau_syn", n, dt)
        fields["tau_mem"] = _time_constant(node, name, "tau_mem", n, dt)
        fields["w_in"] = _optional(node, name, "w_in", n, 1.0)
    else:
        fields["tau_syn"], fields["w_in"] = np.full(n, dt), np.ones(n)
        fields["tau_mem"] = _time_constant(node, name, "tau", n, dt)
    fields["r"] = _optional(node, name, "r", n, 1.0)
    fields["v_leak"] = _optional(node, name, "v_leak", n, 0.0)
    return fields


def decode_lif(node, name: str, dt: float, cuba: bool) -> dict:
    """A NIR CubaLIF (cuba) or LIF node -> du, dv, vth, bias and the input gain to fold into incoming weights: the
    table's reverse functions, row by row."""
    fields = read_fields(node, name, dt, cuba)
    model: dict = {}
    factors: list = []
    for row in TABLE:
        values = row.from_nir(fields, dt, name)
        factors += values.pop("gain", ())
        model.update(values)
    gain = functools.reduce(operator.mul, factors)  # (w_in dt/tau_syn) (r dt/tau_mem), left to right
    if not np.all(np.isfinite(gain)) or np.any(gain <= 0):
        raise RankorderError(f"NIR node {name!r}: the input gain (w_in dt/tau_syn) (r dt/tau_mem) must be > 0, got "
                             f"{gain[~np.isfinite(gain) | (gain <= 0)][0]}")
    return dict(size=fields["v_threshold"].size, du=model["du"], dv=model["dv"], vth=model["vth"],
                bias=model["bias"], gain=gain)
