"""Where rankorder keeps caches (compiled kernels, Brian2's generated code), and why nobody else can plant one.

One variable, ``RANKORDER_CACHE``, names the root for every cache. Without
it the root is the source checkout's ``.cache/`` (when rankorder runs from
one and it is writable), else ``$XDG_CACHE_HOME/rankorder`` (default
``~/.cache/rankorder``): always a folder of the user's own, never a shared
temp path whose name another user can predict.

A cache folder is used only if every directory from the root down to it is
the user's, no symbolic link, and writable by nobody else (:func:`unsafe`):
whoever can write a parent can rename the folder away and put their own in
its place. Folders are created mode 0700. When the chain fails the check,
:func:`private` says why, once per folder on stderr, and hands out a fresh
private temporary folder for this process instead (removed at exit); it
never repairs or uses the unsafe one. A ``RANKORDER_CACHE`` that cannot
hold a cache at all (empty, a file, a path under a file, a place where no
folder can be made) is a user's mistake: :func:`check_variable`.
"""

from __future__ import annotations

import atexit
import os
import shutil
import stat
import sys
import tempfile
from pathlib import Path

from rankorder.errors import RankorderError

VARIABLE = "RANKORDER_CACHE"
_told: set[str] = set()  # the folders whose refusal was already said


def root() -> Path:
    """The cache root (not created); :class:`RankorderError` if ``RANKORDER_CACHE`` is set but empty."""
    env = os.environ.get(VARIABLE)
    if env is not None:
        if not env.strip():
            raise RankorderError(f"{VARIABLE} must name a folder, got {env!r} (unset it for the default)")
        return Path(env).expanduser().absolute()
    repo = Path(__file__).resolve().parents[2]
    if (repo / "pyproject.toml").exists() and os.access(repo, os.W_OK):
        return repo / ".cache"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache") / "rankorder"


def _made(path: Path) -> Path:
    """``path`` as a folder, created mode 0700 if missing; :class:`RankorderError` naming the variable when
    ``RANKORDER_CACHE`` is the reason it cannot be one, else ``OSError``."""
    try:
        path.mkdir(parents=True, exist_ok=True, mode=0o700)
        if not path.is_dir():
            raise NotADirectoryError(20, "Not a directory", str(path))
        return path
    except OSError as e:
        if os.environ.get(VARIABLE) is None:
            raise
        why = "it exists and is not a folder" if path.exists() and not path.is_dir() else e.strerror or str(e)
        raise RankorderError(f"{VARIABLE} = {os.environ[VARIABLE]!r} cannot hold a cache: {str(path)!r}: "
                             f"{why}") from None


def check_variable() -> None:
    """If ``RANKORDER_CACHE`` is set, that it can hold a cache (created if missing); raises RankorderError."""
    if os.environ.get(VARIABLE) is not None:
        r = _made(root())
        if not os.access(r, os.W_OK | os.X_OK):
            raise RankorderError(f"{VARIABLE} = {os.environ[VARIABLE]!r} cannot hold a cache: "
                                 f"{str(r)!r}: not writable")


def unsafe(path: Path) -> str | None:
    """Why ``path`` must not be trusted with code (owned by another user, writable by others), or None."""
    try:
        st = os.lstat(path)
    except OSError as e:
        return f"cannot stat {str(path)!r}: {e.strerror}"
    if stat.S_ISLNK(st.st_mode):
        return f"{str(path)!r} is a symbolic link"
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return f"{str(path)!r} is owned by uid {st.st_uid}, not by this user ({os.getuid()})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"{str(path)!r} is writable by others (mode {stat.S_IMODE(st.st_mode):o})"
    return None


def unsafe_chain(top: Path, folder: Path) -> str | None:
    """Why some directory from ``top`` down to ``folder`` (both included) fails :func:`unsafe`, or None."""
    parts = folder.relative_to(top).parts
    for k in range(len(parts) + 1):
        why = unsafe(top.joinpath(*parts[:k]))
        if why is not None:
            return why
    return None


def scratch(name: str) -> Path:
    """A fresh folder only this process knows (mode 0700, a random name), removed when the process exits."""
    d = Path(tempfile.mkdtemp(prefix=f"rankorder-{name}-"))
    atexit.register(shutil.rmtree, d, ignore_errors=True)
    return d


def private(name: str) -> Path:
    """``root()/name``, created mode 0700, if it and every folder above it up to the root are the user's alone;
    else, with the reason said once on stderr, a :func:`scratch` folder for this process."""
    top = _made(root()).resolve()  # a root that is a link is judged by the folder it leads to
    d = top / name
    why = unsafe(top)
    if why is None:
        try:
            d.mkdir(exist_ok=True, mode=0o700)
        except OSError as e:
            why = f"cannot create {str(d)!r}: {e.strerror}"
        else:
            why = unsafe_chain(top, d)
    if why is None:
        return d
    if str(d) not in _told:
        _told.add(str(d))
        print(f"rankorder: warning: not using the cache folder {str(d)!r}: {why}; using a private temporary "
              f"folder for this run", file=sys.stderr)
    return scratch(name)
