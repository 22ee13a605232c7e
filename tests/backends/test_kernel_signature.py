"""The compiled loop's entry points: ctypes argtypes and restype declared, checked at load against the prototype
the library exports, and a wrong call refused before it reaches the C code."""

import ctypes
import re

import numpy as np
import pytest

from rankorder.backends.numpy import kernel, kernel_signature
from rankorder.backends.numpy.kernel_signature import DECLARED, Mismatch, check, exported, parse

pytestmark = pytest.mark.skipif(kernel.load() is None, reason="the C loop is not available here")


def test_every_entry_point_has_declared_argtypes_and_restype():
    lib = kernel.load()
    run, scatter = lib._lib.ro_run, lib._lib.ro_scatter
    assert len(run.argtypes) == 55 and run.restype is ctypes.c_int64
    assert run.argtypes[:5] == [ctypes.c_int64] * 5 and run.argtypes[5] is ctypes.c_void_p  # n_pops, then size
    assert scatter.argtypes == [ctypes.c_void_p] + [ctypes.c_int64] * 3 + [ctypes.c_void_p] * 2
    assert scatter.restype is None
    assert lib.ro_run.names[:4] == ["k_start", "k_end", "trials", "steps"] and lib.ro_run.names[-1] == "counts"


def test_the_library_exports_the_prototype_it_was_compiled_with():
    text = exported(kernel.load()._lib, "ro_run")
    ret, name, args = parse(text)
    assert (ret, name, len(args)) == ("i64", "ro_run", 55)
    assert args[13] == ("double **", "bias") and args[-4] == ("i32 *", "out")
    assert "/*" not in text  # the comments of the C prototype are not part of it
    assert parse("i64 f(const i64* a, double  ** b)") == ("i64", "f", [("const i64 *", "a"), ("double **", "b")])


@pytest.mark.parametrize("change, said", [
    (lambda d: d.replace("i64 k_end, i64 trials", "i64 trials, i64 k_end"), "argument 1 is 'i64 k_end' in the library, declared 'i64 trials'"),
    (lambda d: d.replace("double **bias", "double *bias"), "argument 13 is 'double **bias' in the library, declared 'double *bias'"),
    (lambda d: d.replace(" i64 *counts", " i64 *counts, i64 extra"), "the library takes 55 arguments, declared 56"),
    (lambda d: d.replace("i64 ro_run(", "void ro_run("), "the library has 'i64 ro_run(...)', declared 'void ro_run(...)'"),
])
def test_a_declaration_that_differs_from_the_library_is_refused(monkeypatch, change, said):
    monkeypatch.setitem(DECLARED, "ro_run", change(DECLARED["ro_run"]))
    with pytest.raises(Mismatch, match="^" + re.escape("ro_run: " + said) + "$"):
        check("ro_run", exported(kernel.load()._lib, "ro_run"))


def test_a_mismatch_at_load_leaves_the_kernel_unavailable_and_says_why(monkeypatch):
    monkeypatch.setattr(kernel, "_lib", None)
    monkeypatch.setattr(kernel, "_error", None)
    monkeypatch.setitem(DECLARED, "ro_scatter", DECLARED["ro_scatter"].replace("i64 lo", "double lo"))
    assert kernel.load() is None
    assert kernel.error() == ("the kernel's entry points are not the declared ones: ro_scatter: argument 3 is "
                              "'i64 lo' in the library, declared 'double lo'")


def _arguments():
    """A well-formed call's arguments of ro_scatter, on zero records (it writes nothing)."""
    dst = kernel.ptrs([np.zeros((1, 3), dtype=np.int64)])
    cursor = np.zeros(1, dtype=np.int64)
    rec = np.zeros((1, 4), dtype=np.int32)
    keep = (dst, cursor, rec)
    return keep, dict(rec=kernel.addr(rec), n=0, trials=1, lo=0, dst=kernel.addr(dst), cursor=kernel.addr(cursor))


def test_a_wrong_call_is_refused_with_the_argument_named():
    scatter = kernel.load().ro_scatter
    keep, args = _arguments()
    assert scatter(**args) is None  # the right call runs
    with pytest.raises(TypeError, match=r"^ro_scatter takes its 6 arguments by name, got 6 by position$"):
        scatter(*args.values())
    with pytest.raises(TypeError, match=r"^ro_scatter: missing argument 'cursor'$"):
        scatter(**{k: v for k, v in args.items() if k != "cursor"})
    with pytest.raises(TypeError, match=r"^ro_scatter: no argument named 'count'$"):
        scatter(**args, count=0)
    with pytest.raises(TypeError, match=r"^ro_scatter: argument 'dst' \(i64 \*\*\) cannot take float 1\.5$"):
        scatter(**(args | {"dst": 1.5}))
    with pytest.raises(TypeError, match=r"^ro_scatter: argument 'n' \(i64\) cannot take float 0\.0$"):
        scatter(**(args | {"n": 0.0}))
    del keep


def test_the_raw_function_refuses_a_short_call_and_a_float_for_a_pointer():
    """Below the by-name wrapper, ctypes itself checks what argtypes declares."""
    raw = kernel.load()._lib.ro_run
    with pytest.raises(TypeError, match="54 given"):
        raw(*([0] * 54))
    with pytest.raises(ctypes.ArgumentError, match="argument 6"):
        raw(*([0] * 5 + [1.5] + [0] * 49))


def test_bind_wraps_every_declared_entry_point():
    entries = kernel_signature.bind(kernel.load()._lib)
    assert sorted(entries) == sorted(DECLARED) == ["ro_run", "ro_scatter"]
