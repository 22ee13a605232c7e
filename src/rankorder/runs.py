"""Run directories: what a run leaves behind, and how exports and reports find things in one.

A run directory holds:

- ``run.json``: what was run (experiment, backend and its settings, seed,
  options), when, and the versions of Python and every package involved;
- ``network.json``: the network as run, with the plastic weights it ended
  with (a trained network), for network runs;
- ``spikes.nix``: the test run's ``Result`` spikes as NIX via neo
  (``training.nix``: the learning runs'), see :mod:`rankorder.backends.neo_io`;
- ``metrics.json``: counts, NeuroBench-style metrics and energy proxies
  (docs/energy.md), decisions and labels;
- the experiment's ``result.json``, ``table.md`` and figure.

A run directory is written into a hidden sibling (``.NAME.partial-*``) and
renamed onto ``NAME`` only when every file is in place, so an interrupted run
leaves no directory that looks complete. Anything that takes
``NETWORK_FILE | RUN_DIR`` goes through :func:`network_from`.
"""

from __future__ import annotations

import contextlib
import datetime
import importlib.metadata
import json
import os
import platform
import shutil
import sys
import tempfile
from pathlib import Path
from dataclasses import dataclass
from typing import Any, Iterator, Mapping

from rankorder import backends, io
from rankorder.backends.neo_io import read_runs, write_results_nix
from rankorder.errors import RankorderError, reading
from rankorder.model import Network, load, save
from rankorder.reports import metrics as metrics_mod

NETWORK_FILE = "network.json"
RUN_FILE = "run.json"
SPIKES_FILE = "spikes.nix"
TRAINING_FILE = "training.nix"
METRICS_FILE = "metrics.json"
RUN_FORMAT = "rankorder-run"

#: distributions whose versions every run records (plus its backend's)
BASE_PACKAGES = ("rankorder", "numpy", "scipy", "matplotlib", "neo", "nixio", "quantities")


def write_network(run_dir: str | Path, trained: Network) -> Path:
    return save(trained, Path(run_dir) / NETWORK_FILE)


def network_from(path: str | Path) -> Network:
    """A network file, or the trained network of a run directory."""
    path = Path(path)
    if path.is_dir():
        f = path / NETWORK_FILE
        if not f.exists():
            raise RankorderError(f"{str(path)!r} is a directory but not a run directory (no {NETWORK_FILE})")
        return load(f)
    if not path.exists():
        raise RankorderError(f"no such network file or run directory: {str(path)!r}")
    return load(path)


_held: set[str] = set()


@contextlib.contextmanager
def locked(directory: str | Path) -> Iterator[None]:
    """Hold an exclusive lock on ``directory`` (created if missing) while writing into it.

    A second writer, from another process, is refused with one line. The lock
    is an advisory ``flock`` on the directory itself: no lock file is left,
    and the kernel drops the lock when its holder exits, killed or not.
    Re-entrant within one process (the CLI holds OUT while a run stages into it).
    """
    import fcntl

    directory = Path(directory)
    key = str(directory.resolve())
    if key in _held:
        yield
        return
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError as e:
        raise RankorderError(f"cannot write into {str(directory)!r}: {e.strerror}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RankorderError(f"another rankorder process is writing into {str(directory)!r}; wait for it "
                                 f"to finish or choose another --out") from None
        _held.add(key)
        try:
            yield
        finally:
            _held.discard(key)
    finally:
        os.close(fd)


_claims = contextlib.ExitStack()
_created: list[Path] = []


def claim(out: str | Path) -> Path:
    """Check ``out`` and hold :func:`locked` on it until :func:`release` (the CLI: for the whole command)."""
    out = io.check_out_dir(out)
    missing = [p for p in [out, *out.parents] if not p.exists()]
    _claims.enter_context(locked(out))
    _created.extend(missing)  # deepest first
    return out


def release() -> None:
    """Drop the claims; remove the folders :func:`claim` created that nothing was written into."""
    _claims.close()
    for d in _created:
        try:
            d.rmdir()
        except OSError:
            break
    _created.clear()


def remove_partials(final: Path) -> None:
    """Remove ``.NAME.partial-*`` / ``.NAME.old-*`` siblings left by a killed run (call under :func:`locked`)."""
    for prefix in (f".{final.name}.partial-", f".{final.name}.old-"):
        for stale in final.parent.glob(prefix + "*"):
            if stale.is_dir() and not stale.is_symlink():
                shutil.rmtree(stale, ignore_errors=True)


@contextlib.contextmanager
def staging(final: str | Path, lock: str | Path | None = None) -> Iterator[Path]:
    """Yield a hidden temporary directory; on success it replaces ``final`` in one rename, else it is removed.

    Holds :func:`locked` on ``lock`` (default: the folder ``final`` is written
    into) throughout, and first removes what a killed run into the same place
    left behind.
    """
    final = Path(final)
    if final.exists() and not final.is_dir():
        raise RankorderError(f"cannot write the directory {str(final)!r}: a file of that name exists")
    with locked(final.parent if lock is None else lock):
        remove_partials(final)
        try:
            try:
                tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.partial-", dir=final.parent))
            except OSError as e:
                raise RankorderError(f"cannot write {str(final)!r}: {e.strerror}") from None
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o777 & ~umask)
            yield tmp
            old = None
            if final.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{final.name}.old-", dir=final.parent))
                os.rmdir(old)
                os.replace(final, old)
            os.replace(tmp, final)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        except BaseException:
            # under the lock every partial sibling is this run's: also one whose mkdtemp a signal cut short
            for partial in final.parent.glob(f".{final.name}.partial-*"):
                shutil.rmtree(partial, ignore_errors=True)
            raise


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def package_versions(backend: str | None = None) -> dict[str, Any]:
    """Python, platform, and the versions of the packages a run of ``backend`` used."""
    dists = list(BASE_PACKAGES)
    if backend and backend != "algorithm":
        entry = backends.REGISTRY.get(backend)
        if entry is not None and entry[1] is not None:
            mapping = importlib.metadata.packages_distributions()
            dists += mapping.get(entry[1], [entry[2] or entry[1]])
    return {"python": sys.version.split()[0], "platform": platform.platform(),
            "packages": {d: _version(d) for d in dict.fromkeys(dists)}}


def _plain(value: Any) -> Any:
    """A JSON value for a setting: numbers, strings, lists and dicts as they are, anything else as its repr."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:  # numpy scalar
        return value.item()
    return repr(value)


def run_record(*, experiment: str, backend: str, seed: int | None, settings: Mapping[str, Any] | None = None,
               options: Mapping[str, Any] | None = None, files: list[str] | None = None) -> dict:
    return {"format": RUN_FORMAT, "schema_version": 1, "experiment": experiment, "backend": backend,
            "settings": _plain(dict(settings or {})), "seed": seed, "options": _plain(dict(options or {})),
            "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "versions": package_versions(backend), "files": sorted(files or [])}


def write_network_run(d: Path, *, network: Network, test, training: list | None = None,
                      labels=None, extra_metrics: Mapping[str, Any] | None = None) -> list[str]:
    """Into directory ``d``: network.json, spikes.nix (+ training.nix), metrics.json. Returns the file names.

    ``test``: the test run's Result (learning off); ``training``: the learning
    runs' Results, in order; ``labels``: the true class of each test trial.
    """
    write_network(d, network)
    write_results_nix({"test": test}, d / SPIKES_FILE)
    files = [NETWORK_FILE, SPIKES_FILE]
    if training:
        write_results_nix({f"train_{k}": r for k, r in enumerate(training)}, d / TRAINING_FILE)
        files.append(TRAINING_FILE)
    m = metrics_mod.network_metrics(network, test, training or [], labels)
    m.update(extra_metrics or {})
    io.write_json(d / METRICS_FILE, m)
    return files + [METRICS_FILE]


def save_run(run_dir: str | Path, test, *, network: Network | None = None, training: list | None = None,
             labels=None, seed: int | None = None, settings: Mapping[str, Any] | None = None,
             experiment: str = "run", options: Mapping[str, Any] | None = None) -> Path:
    """Write a complete run directory for one network run (``test``: its Result), in one rename.

    ``network``: the network to record (default: the Result's, which holds the
    weights the run started with; pass ``network.with_weights(compiled.weights)``
    to record trained weights).
    """
    net = network if network is not None else test.network
    with staging(run_dir) as d:
        files = write_network_run(d, network=net, test=test, training=training, labels=labels,
                                  extra_metrics={"experiment": experiment})
        io.write_json(d / RUN_FILE, run_record(experiment=experiment, backend=test.backend or "unknown", seed=seed,
                                               settings=settings if settings is not None else test.settings,
                                               options=options, files=files + [RUN_FILE]))
    return Path(run_dir)


def read_json(path: Path, what: str) -> dict:
    """A JSON object from ``path``; anything else (not UTF-8, not JSON, not an object) is one line."""
    data = io.read_json(path, what)
    if not isinstance(data, dict):
        raise RankorderError(f"{what} {str(path)!r} must hold a JSON object, got {type(data).__name__}")
    return data


def check_run_dir(path: str | Path) -> Path:
    path = Path(path)
    if not path.is_dir():
        raise RankorderError(f"no such run directory: {str(path)!r}")
    if not (path / RUN_FILE).exists():
        raise RankorderError(f"{str(path)!r} is not a complete run directory (no {RUN_FILE})")
    return path


# ---------------------------------------------------------------- reading a run back

@dataclass
class Run:
    path: Path
    record: dict
    result: dict | None
    metrics: dict | None
    network: Any
    test: Any            # neo_io.Spikes of the test run, or None
    training: dict       # label -> neo_io.Spikes

    @property
    def label(self) -> str:
        return f"{self.path.name} ({self.record.get('backend', '?')}, seed {self.record.get('seed')})"

    def accuracy(self) -> float | None:
        if self.result and "temporal_accuracy" in self.result:
            return float(self.result["temporal_accuracy"])
        if self.metrics and self.metrics.get("accuracy") is not None:
            return float(self.metrics["accuracy"])
        return None


def load_run(path: str | Path) -> Run:
    path = check_run_dir(path)
    record = read_json(path / RUN_FILE, "run record")
    if record.get("format") != RUN_FORMAT:
        raise RankorderError(f"{str(path / RUN_FILE)!r} is not a rankorder run record "
                             f"(format {record.get('format')!r})")
    result = read_json(path / "result.json", "result") if (path / "result.json").exists() else None
    metrics = read_json(path / METRICS_FILE, "metrics") if (path / METRICS_FILE).exists() else None
    network = network_from(path) if (path / NETWORK_FILE).exists() else None
    test, training = None, {}
    if (path / SPIKES_FILE).exists():
        if network is None:
            raise RankorderError(f"{str(path)!r} has spikes but no {NETWORK_FILE}")
        with reading("spike file", path / SPIKES_FILE):  # a truncated or foreign NIX file
            test = read_runs(path / SPIKES_FILE).get("test")
    if (path / TRAINING_FILE).exists():
        with reading("spike file", path / TRAINING_FILE):
            training = read_runs(path / TRAINING_FILE)
    _check_labels(path, metrics, test, network)
    return Run(path, record, result, metrics, network, test, training)


def _check_labels(path: Path, metrics: dict | None, test, network) -> None:
    """``metrics.json``'s labels must be one class per test trial of the recorded spikes."""
    labels = (metrics or {}).get("labels")
    if labels is None or test is None:
        return
    where = f"{str(path / METRICS_FILE)!r}"
    if not isinstance(labels, list) or len(labels) != test.trials:
        n = len(labels) if isinstance(labels, list) else type(labels).__name__
        raise RankorderError(f"{where}: labels must list one class per test trial ({test.trials}), got {n}")
    classes = network.size(network.readout.population) if network is not None and network.readout else None
    for k, c in enumerate(labels):
        if isinstance(c, bool) or not isinstance(c, int) or c < 0 or (classes is not None and c >= classes):
            raise RankorderError(f"{where}: labels[{k}] must be a class index in [0, {classes}), got {c!r}")
