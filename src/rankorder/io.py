"""Atomic file writes (a reader never sees a half-written file), checked reads, and checked output directories."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable

from rankorder.strict_json import strict_json


def atomic_write(path: str | os.PathLike, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` then rename the temp file onto ``path``.

    A ``path`` that names a directory, or a place that cannot be written, is
    one :class:`~rankorder.errors.RankorderError` line, before anything is written.
    """
    from rankorder.errors import RankorderError

    path = Path(path)
    if str(path).strip() in ("", "."):
        raise RankorderError(f"cannot write a file to {str(path)!r}: give a file name")
    if path.is_dir():
        raise RankorderError(f"cannot write the file {str(path)!r}: it is a directory")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:
        raise RankorderError(f"cannot write {str(path)!r}: {e.strerror}") from None
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual permissions
    tmp_path = Path(tmp)
    try:
        write(tmp_path)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


def write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def write_json(path: str | os.PathLike, data: Any) -> Path:
    return write_text(path, json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n")


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


#: longest integer literal a rankorder JSON file may hold (a 64-bit integer has at most 20 digits)
MAX_INT_DIGITS = 24

_BOMS = ((b"\xef\xbb\xbf", "UTF-8 with a byte-order mark"), (b"\xff\xfe\x00\x00", "UTF-32"),
         (b"\x00\x00\xfe\xff", "UTF-32"), (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16"))


def read_text(path: str | os.PathLike, what: str) -> str:
    """The UTF-8 text of ``path``; a missing, unreadable, binary or otherwise encoded file is one line."""
    from rankorder.errors import RankorderError

    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise RankorderError(f"cannot read {what} {str(path)!r}: {e.strerror}") from None
    for bom, name in _BOMS:
        if data.startswith(bom):
            raise RankorderError(f"{what} {str(path)!r} is {name}; rankorder reads plain UTF-8")
    if b"\x00" in data:
        raise RankorderError(f"{what} {str(path)!r} is binary (a NUL byte at offset {data.index(0)}), not text")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise RankorderError(f"{what} {str(path)!r} is not UTF-8 text (byte 0x{data[e.start]:02x} at offset "
                             f"{e.start})") from None


def parse_json(text: str, what: str) -> Any:
    """Strict JSON (rankorder.strict_json): no NaN/Infinity, no duplicate keys, no integer longer than
    :data:`MAX_INT_DIGITS` digits, no nesting deeper than Python's recursion limit; each refusal is one line
    naming ``what``."""
    from rankorder.errors import RankorderError

    return strict_json(text, what, RankorderError, MAX_INT_DIGITS)


#: bytes of Python objects per byte of JSON text, at most (tracemalloc peak: 4.7 for a list of floats,
#: 13.2 for a list of [pre, post] pairs)
JSON_EXPANSION = 16


def read_json(path: str | os.PathLike, what: str) -> Any:
    """:func:`parse_json` of :func:`read_text`, refused first if the parsed file would not fit in memory."""
    from rankorder import budget

    try:
        size = Path(path).stat().st_size
    except OSError:
        size = 0  # read_text says why
    budget.check(f"reading {what} {str(Path(path))!r} ({budget.human(size)})", JSON_EXPANSION * size)
    return parse_json(read_text(path, what), f"{what} {str(Path(path))!r}")


def check_out_dir(out: str | Path, option: str = "--out") -> Path:
    """``out`` if it is, or can become, a directory this user can write; else one line naming it."""
    from rankorder.errors import RankorderError

    if str(out).strip() == "":
        raise RankorderError(f"{option} must name a directory, got ''")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RankorderError(f"{option} {str(out)!r} exists and is not a directory")
    probe = out
    while not probe.exists():
        if probe.is_symlink():
            raise RankorderError(f"{option} {str(out)!r}: {str(probe)!r} is a broken symbolic link")
        probe = probe.parent
    if not probe.is_dir():
        raise RankorderError(f"{option} {str(out)!r} cannot be created: {str(probe)!r} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise RankorderError(f"{option} {str(out)!r} is not writable (no write permission on {str(probe)!r})")
    return out
