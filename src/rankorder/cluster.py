"""A Dask client: an existing scheduler at ``--scheduler ADDRESS``, or a local cluster (sweeps, the Monty benchmark)."""

from __future__ import annotations

from rankorder.errors import RankorderError

#: seconds to wait for an existing ``--scheduler`` before giving up
CONNECT_TIMEOUT = 5


def reachable(scheduler: str) -> None:
    """Fail within seconds, not after Dask's retries, when a tcp:// scheduler's port does not answer."""
    import socket
    from urllib.parse import urlsplit

    url = urlsplit(scheduler if "://" in scheduler else f"tcp://{scheduler}")
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host = port = None
    if url.scheme not in ("tcp", "tls") or not host or port is None:
        raise RankorderError(f"--scheduler must be an address such as tcp://HOST:PORT, got {scheduler!r}")
    try:
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT).close()
    except OSError as e:
        raise RankorderError(f"--scheduler {scheduler!r}: no Dask scheduler answers there "
                             f"({e.strerror or type(e).__name__})") from None


def client(scheduler: str | None, workers: int, processes: bool = False):
    """``(Client, cluster or None)``. A local cluster has ``workers`` threads in this process, or, with
    ``processes``, ``workers`` one-thread worker processes (for work that is not thread-safe)."""
    from distributed import Client, LocalCluster

    if scheduler:
        reachable(scheduler)
        import dask

        try:
            with dask.config.set({"distributed.comm.timeouts.connect": f"{CONNECT_TIMEOUT}s"}):
                return Client(scheduler, timeout=CONNECT_TIMEOUT), None
        except Exception as e:  # noqa: BLE001 - whatever answers there is not a usable Dask scheduler
            raise RankorderError(f"--scheduler {scheduler!r}: cannot connect to a Dask scheduler "
                                 f"({type(e).__name__}: {' '.join(str(e).split())[:120]})") from None
    if processes:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    else:
        cluster = LocalCluster(n_workers=1, threads_per_worker=workers, processes=False, dashboard_address=":0")
    return Client(cluster), cluster
