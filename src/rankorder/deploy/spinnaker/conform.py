"""The SpiNNaker bundle's data-file schema language and its walker: ``conform(value, spec, where, limits)``
refuses, as one :class:`DataError` line naming the field and the value, a value not of the spec's shape and ranges.

Standard library only: the bundle's ``run_spinnaker.py`` carries this code (everything below this docstring) in
place of schema.py's import of it (rankorder.deploy.spinnaker.script_text).
"""

import math


class DataError(Exception):
    """A data file of the bundle is malformed or outside the limits: the message is one line."""


# A spec is a tuple: ("obj", {field: spec}, optional fields) | ("map", value spec) (any names) | ("list", item
# spec) | ("row", (spec, ...), names) (a list of exactly these) | ("int", lo, hi) | ("num", lo, hi, open) (a finite
# number, open: the bounds themselves excluded) | ("str", choices or None) | ("const", value) | ("null",) |
# ("either", (spec, ...)) | ("numbers", lo, hi, open) (a number, or a list of them: one per neuron).
# A bound that is a string names a LIMITS entry ("-name": its negative).


def show(v):
    """``v``'s repr, cut to 60 characters: a refusal stays one short line."""
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _kind(v):
    names = {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null",
             int: "an integer", float: "a number"}
    return names.get(type(v), type(v).__name__)


def _bound(b, limits):
    if isinstance(b, str):
        return -limits[b[1:]] if b.startswith("-") else limits[b]
    return b


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number(v, where, lo, hi, is_open, what="a number"):
    if not _is_number(v):
        raise DataError(f"{where} = {show(v)}: must be {what}")
    f = float(v) if abs(v) < 1e300 else math.inf
    if not (math.isfinite(f) and (lo < f < hi if is_open else lo <= f <= hi)):
        raise DataError(f"{where} = {show(v)}: must be a finite number in {'(' if is_open else '['}{lo:g}, {hi:g}"
                        f"{')' if is_open else ']'}")


def _at(where, key):
    return f"{where}.{key}" if where else str(key)


def _lead(where):
    return f"{where}: " if where else ""


def conform(v, spec, where, limits):
    """Refuse ``v`` (the field ``where``, "" at the top) unless it has the shape and ranges of ``spec``."""
    kind = spec[0]
    if kind == "obj":
        if not isinstance(v, dict):
            raise DataError(f"{_lead(where)}must be an object, got {_kind(v)}")
        fields, optional = spec[1], spec[2]
        for k in v:
            if k not in fields:
                raise DataError(f"{_lead(where)}unknown field {show(k)} (known: {', '.join(fields)})")
        for k, s in fields.items():
            if k in v:
                conform(v[k], s, _at(where, k), limits)
            elif k not in optional:
                raise DataError(f"{_lead(where)}missing field {k!r}")
    elif kind == "map":
        if not isinstance(v, dict):
            raise DataError(f"{_lead(where)}must be an object, got {_kind(v)}")
        for k, x in v.items():
            conform(x, spec[1], _at(where, k), limits)
    elif kind == "list":
        if not isinstance(v, list):
            raise DataError(f"{_lead(where)}must be a list, got {_kind(v)}")
        for i, x in enumerate(v):
            conform(x, spec[1], f"{where}[{i}]", limits)
    elif kind == "row":
        if not isinstance(v, list) or len(v) != len(spec[1]):
            got = f"{len(v)} items" if isinstance(v, list) else _kind(v)
            raise DataError(f"{where} = {show(v)}: must be a list of {len(spec[1])} ({', '.join(spec[2])}), "
                            f"got {got}")
        for i, (x, s) in enumerate(zip(v, spec[1])):
            conform(x, s, f"{where}[{i}] ({spec[2][i]})", limits)
    elif kind == "int":
        lo, hi = _bound(spec[1], limits), _bound(spec[2], limits)
        if isinstance(v, bool) or not isinstance(v, int):
            raise DataError(f"{where} = {show(v)}: must be an integer")
        if not lo <= v <= hi:
            raise DataError(f"{where} = {show(v)}: must be an integer in {lo}..{hi}")
    elif kind == "num":
        _number(v, where, _bound(spec[1], limits), _bound(spec[2], limits), spec[3])
    elif kind == "numbers":
        lo, hi = _bound(spec[1], limits), _bound(spec[2], limits)
        if isinstance(v, list):
            for i, x in enumerate(v):
                _number(x, f"{where}[{i}]", lo, hi, spec[3])
        else:
            _number(v, where, lo, hi, spec[3], "a number or a list of numbers")
    elif kind == "str":
        if not isinstance(v, str):
            raise DataError(f"{where} = {show(v)}: must be a string")
        if spec[1] is not None and v not in spec[1]:
            raise DataError(f"{where} = {show(v)}: must be one of {', '.join(map(repr, spec[1]))}")
    elif kind == "const":
        if v != spec[1] or type(v) is not type(spec[1]):
            raise DataError(f"{where} = {show(v)}: must be {spec[1]!r}")
    elif kind == "null":
        if v is not None:
            raise DataError(f"{where} = {show(v)}: must be null")
    elif kind == "either":
        for s in spec[1]:
            try:
                conform(v, s, where, limits)
                return
            except DataError:
                pass
        conform(v, spec[1][-1], where, limits)  # the last choice says why
    else:
        raise AssertionError(kind)
