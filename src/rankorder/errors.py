"""Errors that describe a user's mistake (bad argument, bad file).

They subclass :class:`ValueError`; the CLI prints them as one line and exits 2
(docs/reliability.md).
"""

from __future__ import annotations

import contextlib
import os
from typing import Iterator


class RankorderError(ValueError):
    """A user-facing error: the message names the thing and the offending value."""


class BackendUnavailable(RankorderError):
    """A backend whose optional package is missing; the message says what to install."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C raises ``KeyboardInterrupt``: every cleanup of an interrupt (a run directory
    being written, a sweep's Dask futures, a Lava runtime's workers) holds for it too."""


def _brief(e: BaseException, limit: int = 200) -> str:
    text = " ".join(str(e).split()) or type(e).__name__
    return text if len(text) <= limit else text[:limit - 3] + "..."


@contextlib.contextmanager
def reading(what: str, path: str | os.PathLike) -> Iterator[None]:
    """Turn any error raised while parsing a user's file into one :class:`RankorderError`.

    For foreign readers (h5py, nir, neo, tomllib): whatever they raise on a
    malformed file (OSError, KeyError, AssertionError, RecursionError, ...) is
    the file's fault, not a bug of rankorder's, and is reported with the
    file's name. A :class:`RankorderError` passes through unchanged; an
    interrupt or ``MemoryError`` is not caught.
    """
    try:
        yield
    except RankorderError:
        raise
    except RecursionError:
        raise RankorderError(f"cannot read {what} {str(path)!r}: nested too deeply") from None
    except OSError as e:
        raise RankorderError(f"cannot read {what} {str(path)!r}: {e.strerror or _brief(e)}") from None
    except Exception as e:  # noqa: BLE001 - a foreign library's complaint about the file
        raise RankorderError(f"cannot read {what} {str(path)!r}: {type(e).__name__}: {_brief(e)}") from None
