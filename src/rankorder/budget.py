"""A resource budget: estimate the memory a network, a run or an experiment needs before building it.

Estimates come from sizes alone (neurons, synapses, steps,
trials, seeds, objects), never from allocating. :func:`check` refuses, with
one line naming what, the estimate and the available memory, anything that
would not fit; ``rankorder --max-memory SIZE`` (or ``RANKORDER_MAX_MEMORY``)
replaces the machine's available memory as the limit. :data:`LIMITS` bounds
the CLI's counts, each with the reason (docs/reliability.md).
"""

from __future__ import annotations

import os
import re

from rankorder.errors import RankorderError

#: bytes per synapse while a projection is built: its float64 weight and the temporaries of validation
#: (16 measured by tracemalloc for 10^6 one_to_one and all_to_all synapses read from a file), and the bool
#: mask a backend may ask of an all_to_all projection; no (pre, post) matrix is made for the others
SYNAPSE_BYTES = 8 + 1 + 8 + 8
#: bytes more per synapse of an explicit connector, which lists it: the int64 pre and post indices as read,
#: as stored, and the order check (56 in all measured for 2 x 10^5 synapses read from a file)
LISTED_SYNAPSE_BYTES = 40
#: bytes per neuron of a LIF population (bias, u, v, spike flags, refractory counter) in a simulator
NEURON_BYTES = 64

#: bytes per traversal simulated on a backend (spikes of the default traversal network, 374 steps x 200
#: neurons): `experiment traversal --backend numpy --train 20` grew from 113 MB (--trials 20) to 148 MB
#: (--trials 400) of peak RSS, 46 KiB per test traversal; rounded up
SIMULATED_TRAVERSAL_BYTES = 48 * 1024

#: bytes per local worker process of `rankorder monty benchmark`: a protocol worker peaked at 1.07 GB of RSS
#: (VmHWM of both workers of `--protocol 10distinctobj`, evaluating with the trained models); rounded up
MONTY_WORKER_BYTES = 5 * 2**28

#: name -> (upper bound, why). A count above its bound is refused before any work.
LIMITS: dict[str, tuple[int, str]] = {
    "trials": (10**6, "test traversals per object; 10^6 already takes hours"),
    "train": (10**6, "training traversals per object; 10^6 already takes hours"),
    "repeats": (10**4, "runs per noise level; the interval of the mean shrinks as 1/sqrt(repeats)"),
    "steps": (10**7, "lambda-learning steps; the paper converges in 300"),
    "seeds": (10**5, "seeds per point; a 95 % interval needs tens"),
    "seed": (2**63 - 1, "NumPy seeds are 64-bit"),
    "objects": (10**5, "objects per task; each is generated and learned"),
    "classes": (10**5, "classes; each adds a detector population of features x levels neurons"),
    "features": (10**5, "features; the detectors grow as features^2 x levels per class"),
    "contacts": (10**5, "contacts per traversal"),
    "levels": (10**4, "threshold levels per detector"),
    "test": (10**6, "test sweeps per object"),
    "workers": (1024, "threads of the local cluster"),
}

_UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 2**10, "kib": 2**10, "m": 2**20, "mb": 2**20, "mib": 2**20,
          "g": 2**30, "gb": 2**30, "gib": 2**30, "t": 2**40, "tb": 2**40, "tib": 2**40}
_override: int | None = None


def bounded(value: int, name: str, option: str | None = None) -> int:
    """``value`` if it is within :data:`LIMITS` for ``name``; otherwise one line that says why."""
    limit, why = LIMITS[name]
    if not isinstance(value, bool) and isinstance(value, int) and value > limit:
        raise RankorderError(f"{option or name} must be <= {limit:,} ({why}), got {value:,}")
    return value


def parse_size(text: str, what: str = "--max-memory") -> int:
    """``"8G"``, ``"512MiB"``, ``"1e9"`` -> bytes."""
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?(?:[eE][0-9]+)?)\s*([A-Za-z]*)\s*", str(text))
    if not m or m.group(2).lower() not in _UNITS:
        raise RankorderError(f"{what} must be a size such as 8G, 512M or 1e9 (bytes), got {text!r}")
    n = float(m.group(1)) * _UNITS[m.group(2).lower()]
    if not 0 < n < 2**63:
        raise RankorderError(f"{what} must be a positive size below 8 EiB, got {text!r}")
    return int(n)


def set_limit(size: str | None) -> None:
    """The ``--max-memory`` override (None: the machine's available memory)."""
    global _override
    _override = None if size is None else parse_size(size)


def override() -> int | None:
    """The ``--max-memory`` limit in bytes, if one is set for this command."""
    return _override


def available() -> int:
    """Bytes this process may use: ``--max-memory``, else RANKORDER_MAX_MEMORY, else MemAvailable + free swap."""
    if _override is not None:
        return _override
    env = os.environ.get("RANKORDER_MAX_MEMORY")
    if env:
        return parse_size(env, "RANKORDER_MAX_MEMORY")
    try:
        info = {}
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                key, _, rest = line.partition(":")
                info[key] = int(rest.split()[0]) * 1024
        return info.get("MemAvailable", info.get("MemFree", 0)) + info.get("SwapFree", 0)
    except (OSError, ValueError, IndexError):
        try:
            return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")
        except (ValueError, OSError, AttributeError):
            return 2**63 - 1  # unknown: do not refuse


def human(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} EiB"  # pragma: no cover


def check(what: str, estimate: float) -> float:
    """Refuse ``what`` when its memory ``estimate`` (bytes) exceeds :func:`available`."""
    have = available()
    if estimate > have:
        source = "--max-memory" if _override is not None else "available memory"
        raise RankorderError(f"{what} needs an estimated {human(estimate)}, more than the {human(have)} of "
                             f"{source} (rankorder --max-memory SIZE overrides)")
    return estimate


def simulated_bytes(traversals: int) -> int:
    """Memory of ``traversals`` traversals of the traversal network run on a simulator backend."""
    return traversals * SIMULATED_TRAVERSAL_BYTES


def network_bytes(neurons: int, synapses: int, listed: int = 0) -> int:
    """Memory to build a network of ``neurons`` LIF neurons whose projections hold ``synapses`` synapses
    (an all-to-all projection pre x post, a one-to-one one n, an explicit one those it lists), ``listed``
    of them listed by explicit connectors."""
    return neurons * NEURON_BYTES + synapses * SYNAPSE_BYTES + listed * LISTED_SYNAPSE_BYTES


def prediction_bytes(objects: int, train: int, test: int, contacts: int, features: int) -> int:
    """Memory of one prediction point: the traversals (features and 3-D locations per contact) and the
    dense baseline's test x train distance matrix with its temporaries (experiments/methods.py)."""
    n_train, n_test = objects * train, objects * test
    traversals = 8 * (n_train + n_test) * contacts * (features + 6)
    return traversals + 3 * 8 * n_test * n_train


def check_task_params(params, what: str) -> None:
    """Bound a prediction's task sizes (:data:`LIMITS`) and refuse one whose memory would not fit."""
    for name, limit_name in (("objects", "objects"), ("train", "train"), ("test", "test"),
                             ("contacts", "contacts"), ("classes", "classes"), ("n_features", "features")):
        bounded(getattr(params, name), limit_name, f"{what} {name}")
    objects = max(params.objects, params.classes)
    check(f"{what} ({objects:,} objects, {params.train:,} + {params.test:,} sweeps each, {params.contacts:,} "
          f"contacts)", prediction_bytes(objects, params.train, params.test, params.contacts, params.n_features))
