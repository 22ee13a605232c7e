"""The compiled loop's entry points as ctypes declares them, checked at load against the library's own.

``_kernel.c`` writes each entry point's prototype once, in a macro that both defines the function and is
exported as a string (``ro_run_signature``, ``ro_scatter_signature``). :data:`DECLARED` below is what
Python calls them with; :func:`bind` compares the two, argument by argument (type and name, in order), sets
``argtypes`` and ``restype`` from the declaration, and wraps each function in an :class:`Entry` that takes
its arguments by name only, so that neither an argument-order slip nor a missing, extra or wrongly typed
argument reaches the C code: each raises ``TypeError`` naming the argument.
"""

from __future__ import annotations

import ctypes
import re

#: C types as ctypes passes them: integers by value, every pointer as an address (an int or None)
_BY_VALUE = {"i64": ctypes.c_int64, "void": None}

#: what Python calls each entry point with: its prototype, as in _kernel.c (comments and spacing aside)
DECLARED = {
    "ro_run": """i64 ro_run(i64 k_start, i64 k_end, i64 trials, i64 steps,
        i64 n_pops, const i64 *size, const i64 *depth, const i64 *refractory, const i64 *reset_interval,
        const i64 *reset_offset, const double *keep_u, const double *keep_v, const double *vth,
        double **bias, const u8 *bias_shared, double **u, double **v, i64 **ref_end, double **ring,
        u8 **pending, u8 *stable, u8 *rest,
        i64 n_inputs, const i64 *in_size, u8 **raster, u8 **spk, u8 *fired,
        i64 n_proj, const i64 *pre, const i64 *post, const i64 *delay, const i64 *kind, double **W,
        i64 **indptr, i64 **indices, double **data, double *tmp,
        const u8 *learn, const double *A_plus, const double *A_minus, const double *dx, const double *dy,
        const double *w_min, const double *w_max, const u8 *full, u8 **mask, double **x, double **y,
        u8 *x_live, u8 *y_live, u8 *clean,
        i32 *out, i64 *n_out, i64 cap, i64 *counts)""",
    "ro_scatter": "void ro_scatter(const i32 *rec, i64 n, i64 trials, i64 lo, i64 **dst, i64 *cursor)",
}


class Mismatch(Exception):
    """The library's prototype of an entry point is not the one declared here."""


def parse(prototype: str) -> tuple[str, str, list[tuple[str, str]]]:
    """``"i64 f(const i64 *a, i64 b)"`` -> ("i64", "f", [("const i64 *", "a"), ("i64", "b")]), spacing
    normalised (``T*`` and ``T *`` are the same)."""
    m = re.fullmatch(r"\s*(.+?)\s*\b(\w+)\s*\((.*)\)\s*", " ".join(prototype.split()), re.S)
    if m is None:
        raise Mismatch(f"not a C prototype: {prototype[:80]!r}")
    args = []
    for part in m.group(3).split(","):
        a = re.fullmatch(r"\s*(.+?)\s*(\w+)\s*", part)
        if a is None:
            raise Mismatch(f"{m.group(2)}: cannot read the argument {part.strip()!r}")
        args.append((_type(a.group(1)), a.group(2)))
    return _type(m.group(1)), m.group(2), args


def _type(text: str) -> str:
    return re.sub(r"\s*\*\s*", " *", " ".join(text.split())).replace("* *", "**").strip()


def _text(arg: tuple[str, str]) -> str:
    """("double **", "bias") -> "double **bias"."""
    t, n = arg
    return t + n if t.endswith("*") else f"{t} {n}"


def _ctype(c_type: str):
    if "*" in c_type:
        return ctypes.c_void_p
    if c_type not in _BY_VALUE:
        raise Mismatch(f"no ctypes type declared for C type {c_type!r}")
    return _BY_VALUE[c_type]


def exported(lib, name: str) -> str:
    """The prototype the library exports for ``name`` (its ``<name>_signature`` string); ``AttributeError`` if
    it exports none."""
    try:
        text = ctypes.c_char.in_dll(lib, f"{name}_signature")
    except ValueError:  # what ctypes raises for a missing symbol here
        raise AttributeError(f"the library exports no {name}_signature") from None
    return ctypes.string_at(ctypes.addressof(text)).decode("ascii")


def check(name: str, library_prototype: str) -> tuple[str, list[tuple[str, str]]]:
    """The declared (return type, arguments) of ``name``; :class:`Mismatch` where the library's differ."""
    want_ret, want_name, want = parse(DECLARED[name])
    got_ret, got_name, got = parse(library_prototype)
    if (got_ret, got_name) != (want_ret, want_name):
        raise Mismatch(f"{name}: the library has '{got_ret} {got_name}(...)', declared '{want_ret} {want_name}(...)'")
    if len(got) != len(want):
        raise Mismatch(f"{name}: the library takes {len(got)} arguments, declared {len(want)}")
    for i, (g, w) in enumerate(zip(got, want)):
        if g != w:
            raise Mismatch(f"{name}: argument {i} is '{_text(g)}' in the library, declared '{_text(w)}'")
    return want_ret, want


class Entry:
    """A checked entry point: called with every argument by name, exactly those of its prototype."""

    def __init__(self, function, name: str, ret: str, args: list[tuple[str, str]]):
        self.name, self.function, self.args = name, function, args
        self.names = [n for _, n in args]
        function.argtypes = [_ctype(t) for t, _ in args]
        function.restype = _ctype(ret)

    def __call__(self, *positional, **named):
        if positional:
            raise TypeError(f"{self.name} takes its {len(self.names)} arguments by name, got {len(positional)} "
                            "by position")
        try:
            values = [named.pop(n) for n in self.names]
        except KeyError as e:
            raise TypeError(f"{self.name}: missing argument {e.args[0]!r}") from None
        if named:
            raise TypeError(f"{self.name}: no argument named {sorted(named)[0]!r}")
        try:
            return self.function(*values)
        except ctypes.ArgumentError as e:  # ctypes numbers them from 1
            i = int(re.match(r"argument (\d+)", str(e)).group(1)) - 1
            t, n = self.args[i]
            raise TypeError(f"{self.name}: argument {n!r} ({t}) cannot take {type(values[i]).__name__} "
                            f"{values[i]!r}") from None


def bind(lib) -> dict[str, Entry]:
    """Every declared entry point of ``lib``, checked against its exported prototype; :class:`Mismatch` if one
    differs, ``AttributeError`` if one is missing."""
    out = {}
    for name in DECLARED:
        ret, args = check(name, exported(lib, name))
        out[name] = Entry(getattr(lib, name), name, ret, args)
    return out
