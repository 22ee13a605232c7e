"""The compiled step loop (``_kernel.c``): built once per machine with the system C compiler, loaded by ctypes.

It performs the NumPy loop's double operations in the same order, compiled
without fused multiply-add (``-ffp-contract=off``) or fast math, so results are
bit for bit those of the NumPy loop (tests/backends check both against the
literal loop). Without a C compiler the reference runs its NumPy loop.

The shared library is cached in ``numpy-kernel/`` under the cache root
(:mod:`rankorder.cache`: ``$RANKORDER_CACHE``, else the checkout's ``.cache/``
or the XDG cache dir), keyed by a hash of the source and the compile command.
It is loaded only from a folder the user owns and nobody else can write, below
parents that are the user's alone too (:func:`rankorder.cache.private`: else a
fresh private folder for this process), and only if its sha256 equals the one
recorded when it was built; otherwise it is rebuilt. A library that does not
load or lacks the kernel's entry points is removed and built again. Each entry
point's ctypes ``argtypes`` and ``restype`` are declared in kernel_signature.py
and checked at load against the prototype the library exports; a difference
leaves the kernel unavailable (``error()`` names the argument).
``RANKORDER_NUMPY_ENGINE=numpy`` disables the kernel.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sysconfig
import tempfile
from pathlib import Path

import numpy as np

from rankorder.backends.numpy import kernel_signature

SOURCE = Path(__file__).with_name("_kernel.c")
FLAGS = ["-O3", "-march=native", "-std=c99", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math", "-fno-strict-aliasing"]
_lib = None
_error: str | None = None


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _trusted(so: Path) -> bool:
    """``so`` is ours, not writable by others, and its sha256 is the one recorded beside it at build."""
    from rankorder import cache

    record = so.with_suffix(".sha256")
    if not so.exists() or not record.exists() or cache.unsafe(so) or cache.unsafe(record):
        return False
    try:
        return record.read_text(encoding="ascii").strip() == _digest(so)
    except (OSError, UnicodeDecodeError):
        return False


def _build(cc: str, d: Path, so: Path) -> str | None:
    """Compile into ``d`` and record the library's sha256; returns an error message or None."""
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=d)
    os.close(fd)
    out = subprocess.run([cc, *FLAGS, str(SOURCE), "-o", tmp], capture_output=True, text=True)
    if out.returncode != 0:
        os.unlink(tmp)
        return f"C compile failed: {out.stderr.strip()[:300]}"
    os.chmod(tmp, 0o700)
    fd, rec = tempfile.mkstemp(suffix=".sha256", dir=d)
    with os.fdopen(fd, "w", encoding="ascii") as f:
        f.write(_digest(Path(tmp)) + "\n")
    os.replace(rec, so.with_suffix(".sha256"))
    os.replace(tmp, so)  # atomic: a concurrent build never loads half a library
    return None


def _compiler() -> str | None:
    cc = os.environ.get("CC") or (sysconfig.get_config_var("CC") or "").split(" ")[0] or "cc"
    for c in (cc, "cc", "gcc", "clang"):
        if c and shutil.which(c):
            return shutil.which(c)
    return None


def _cpu() -> str:
    """The CPU's model and flags: ``-march=native`` code is only reused on the same kind of CPU."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        import platform

        return platform.machine() + platform.processor()
    return ";".join(sorted({ln for ln in lines if ln.startswith(("model name", "flags"))}))


def load():
    """The loaded kernel, or None (then ``error()`` says why)."""
    global _lib, _error
    if _lib is not None or _error is not None:
        return _lib
    if os.environ.get("RANKORDER_NUMPY_ENGINE", "").lower() == "numpy":
        _error = "disabled by RANKORDER_NUMPY_ENGINE=numpy"
        return None
    cc = _compiler()
    if cc is None:
        _error = "no C compiler found (set CC)"
        return None
    src = SOURCE.read_bytes()
    key = hashlib.sha256(src + " ".join([cc] + FLAGS + [_cpu()]).encode()).hexdigest()[:16]
    from rankorder import cache

    try:
        d = cache.private("numpy-kernel")  # a scratch folder of this process's if the cache's is not safe
        so = d / f"kernel-{key}.so"
        if not _trusted(so):
            _error = _build(cc, d, so)
            if _error is not None:
                return None
        try:
            lib = _open(so)
        except (OSError, AttributeError):  # broken, or not our kernel though its sha256 is the recorded one
            for f in (so, so.with_suffix(".sha256")):
                f.unlink(missing_ok=True)  # the next process builds it again here
            so = cache.scratch("numpy-kernel") / so.name  # a path never loaded: dlopen keeps what it opened
            _error = _build(cc, so.parent, so)
            if _error is not None:
                return None
            lib = _open(so)
    except (OSError, AttributeError) as e:
        _error = f"cannot build or load the kernel: {e}"
        return None
    except kernel_signature.Mismatch as e:  # the declaration is wrong, not the library: rebuilding cannot help
        _error = f"the kernel's entry points are not the declared ones: {e}"
        return None
    _lib = lib
    return lib


class Kernel:
    """The loaded library's entry points (``ro_run``, ``ro_scatter``), each a kernel_signature.Entry: declared
    ``argtypes`` and ``restype``, checked against the library's own prototype, called by argument name."""

    def __init__(self, so: Path):
        self.path = str(so)
        self._lib = ctypes.CDLL(self.path)
        entries = kernel_signature.bind(self._lib)
        self.ro_run, self.ro_scatter = entries["ro_run"], entries["ro_scatter"]


def _open(so: Path) -> Kernel:
    """The library at ``so`` with the kernel's entry points; ``OSError`` or ``AttributeError`` if it has none,
    kernel_signature.Mismatch if one's prototype is not the declared one."""
    return Kernel(so)


def error() -> str | None:
    return _error


def addr(a: np.ndarray | None) -> int:
    """The data pointer of ``a`` (None -> NULL). A writable contiguous array's through the buffer protocol, about
    three times as fast as its ``__array_interface__``, which builds a dict."""
    if a is None:
        return 0
    if a.flags.writeable and a.flags.c_contiguous and a.nbytes:
        return ctypes.addressof(ctypes.c_char.from_buffer(a))
    return a.__array_interface__["data"][0]


def ptrs(arrays) -> np.ndarray:
    """An array of the data pointers of ``arrays`` (None -> NULL), to pass as ``T **``."""
    return np.array([0 if a is None else a.__array_interface__["data"][0] for a in arrays], dtype=np.uintp)


def i64(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.int64)


def f64(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.float64)


def u8(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.uint8)
