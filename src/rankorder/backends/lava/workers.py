"""The processes a Lava runtime forks, and their end: they die with the process that made them and leave SIGINT
and SIGTERM to it; ``Workers.kill`` SIGKILLs them after an interrupt (graph.py's docstring, "Workers").

Standalone (the standard library only): a Loihi 2 bundle's ``lava_graph.py`` carries this code (everything below
this docstring) in place of graph.py's import of it (rankorder.deploy.loihi2.bundle.graph_source).
"""

import contextlib
import ctypes
import multiprocessing
import os
import signal


def _libc_prctl():
    """libc's ``prctl``, looked up now: a forked child of a threaded process must not ``dlopen``."""
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # not Linux
        return None


_PRCTL = _libc_prctl()
_PR_SET_PDEATHSIG = 1
_STOP = (signal.SIGINT, signal.SIGTERM)
_forking = 0  # > 0 while a runtime forks its workers
_forker = 0  # the pid that is forking


def _before_fork() -> None:
    global _forker
    _forker = os.getpid()


def _worker_started() -> None:
    """In each process a runtime forks: die with the parent, leave SIGINT and SIGTERM to it."""
    if not _forking:
        return
    for s in _STOP:
        signal.signal(s, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP)
    if _PRCTL is not None:
        _PRCTL(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != _forker:  # the parent died before prctl took hold
        os._exit(1)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=_before_fork, after_in_child=_worker_started)


class Workers:
    """The processes one Lava runtime forks (``with workers.forking(): create_runtime()``), to kill them."""

    def __init__(self):
        self.procs: list = []
        self.killed = False

    @contextlib.contextmanager
    def forking(self):
        global _forking
        before = set(multiprocessing.active_children())
        # held back while forking: a signal between a fork and its hooks would leave a lock taken (logging's)
        # in the parent or raise in the child; it is raised here when the forks are done
        held = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP) if hasattr(signal, "pthread_sigmask") else None
        _forking += 1
        try:
            yield
        finally:  # interrupted half-way too: what was forked so far
            _forking -= 1
            self.procs += [p for p in multiprocessing.active_children() if p not in before]
            if held is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, held)

    def kill(self, runtime) -> None:
        """SIGKILL every worker forked under :meth:`forking` and tell ``runtime`` (Lava's) it is gone, so that
        nothing (its ``stop``, its ``__del__``) waits for an answer from them."""
        self.killed = True
        for p in self.procs:
            with contextlib.suppress(OSError, ValueError):
                p.kill()
        for p in self.procs:
            with contextlib.suppress(OSError, ValueError, AssertionError):
                multiprocessing.process.BaseProcess.join(p, 5)  # Lava's SystemProcess.join has no timeout
        self.procs = []
        if runtime is None:
            return
        runtime._is_started = False
        runtime._is_running = False
        # the channels' shared memory: its manager, killed, can no longer unlink it
        smm = getattr(getattr(runtime, "_messaging_infrastructure", None), "smm", None)
        for h in getattr(smm, "_shared_memory_handles", ()):
            with contextlib.suppress(BufferError, OSError):
                h.close()
            with contextlib.suppress(OSError):
                h.unlink()
