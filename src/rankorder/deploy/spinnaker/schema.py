"""The SpiNNaker bundle's data files: their schema, the checks against sPyNNaker's ranges, and a run's cost.

Written once, used twice: rankorder's export copies this file's code (everything below this docstring) into
the bundle's ``run_spinnaker.py``, after ``LIMITS = {...}`` (limits.SPYNNAKER_RANGES), with the code of its schema
language (conform.py) and of the strict JSON reader (rankorder/strict_json.py) in place of their imports, so the
script checks its data/ with no rankorder installed; ``checking.check_bundle`` calls the same functions from rankorder. It uses
the standard library only and never runs anything it reads. Every refusal is one :class:`DataError` whose
message names the file, the field and the value (docs/reliability.md, docs/deploy.md).
"""

import math
import os
import stat

from rankorder.deploy.spinnaker.conform import DataError, conform, show
from rankorder.strict_json import RANKORDER_WORDS, json_nesting, strict_json

#: the bundle's data files, relative to the bundle
NETWORK_FILE = "data/network.json"
STIMULUS_FILE = "data/stimulus.json"
#: largest data file read, in bytes, checked before it is read (both together then parse to well under the
#: memory budget: at most JSON_EXPANSION bytes of Python objects per byte of text)
MAX_FILE_BYTES = 128 * 2**20
#: deepest nesting of objects and lists, counted before parsing (the files need 6: stimulus.json's spike times)
MAX_DEPTH = 8
#: longest integer literal (a 64-bit integer has 20 digits; Python parses a longer one in quadratic time)
MAX_INT_DIGITS = 24
#: the run's budget: steps of one trial (``--max-steps`` raises it), and the estimated memory
DEFAULT_MAX_STEPS = 100_000
MEMORY_BUDGET_BYTES = 4 * 2**30
#: the memory estimate's assumptions (bytes): parsed JSON per byte of text; per synapse and per neuron held by
#: the simulator (NEST or sPyNNaker's host side); per neuron-step recorded, were every neuron to fire every step
JSON_EXPANSION = 16
BYTES_PER_SYNAPSE = 100
BYTES_PER_NEURON = 2000
BYTES_PER_RECORDED_SPIKE = 16
#: IF_curr_exp's parameters, and which must be positive
PARAMS = ("cm", "tau_m", "tau_syn_E", "tau_syn_I", "v_rest", "v_reset", "tau_refrac", "v_thresh", "i_offset")
POSITIVE = ("cm", "tau_m", "tau_syn_E", "tau_syn_I")
#: the step, in ms (rankorder's network files: 1 us to 100 ms)
DT_MS = (0.001, 100.0)
#: a whole number of steps is within this of an integer
WHOLE = 1e-6
#: the strict JSON reader's words for the data files
DATA_WORDS = {**RANKORDER_WORDS, "invalid": "{where}: not valid JSON: {msg} at line {line} column {column}"}


# ---- the schema, as data ---------------------------------------------------------------------------------------
# A spec is a tuple of conform.py's language.

_NAME = ("str", None)
_PARAM = ("numbers", "-max_abs_parameter", "max_abs_parameter", True)
_POSITIVE_PARAM = ("numbers", 0.0, "max_abs_parameter", True)
_INDEX = ("int", 0, "max_population_size")
_STDP = ("obj", {k: ("num", -1e300, 1e300, False)
                 for k in ("A_plus", "A_minus", "tau_plus", "tau_minus", "w_min", "w_max")}, ())

NETWORK = ("obj", {
    "format": ("const", "rankorder-spinnaker"),
    "name": _NAME,
    "dt_ms": ("num", DT_MS[0], DT_MS[1], False),
    "t0": ("int", 0, 1000),
    "profile": ("map", ("num", 0.0, 1e300, True)),
    "populations": ("list", ("obj", {
        "name": _NAME, "size": ("int", 1, "max_population_size"), "v_scale": ("num", 0.0, 1e300, True),
        "params": ("obj", {k: _POSITIVE_PARAM if k in POSITIVE else _PARAM for k in PARAMS}, ())}, ())),
    "inputs": ("list", ("obj", {"name": _NAME, "size": ("int", 1, "max_population_size")}, ())),
    "projections": ("list", ("obj", {
        "name": _NAME, "pre": _NAME, "post": _NAME, "receptor": ("str", ("excitatory", "inhibitory")),
        "nA_per_weight": ("num", 0.0, 1e300, True), "tail_of": _NAME, "frozen_stdp": _STDP,
        "connections": ("list", ("row", (_INDEX, _INDEX, ("num", "-max_abs_weight_nA", "max_abs_weight_nA", True),
                                         ("num", 0.0, 1e300, True)), ("pre", "post", "weight nA", "delay ms")))},
        ("tail_of", "frozen_stdp"))),
    "resets": ("list", ("obj", {"population": _NAME, "interval": ("int", 1, 10**9), "offset": ("int", 0, 10**9)},
                        ())),
    "readout": ("either", (("null",), ("obj", {"population": _NAME, "rule": ("str", ("first_spike", "most_spikes")),
                                               "tie": ("str", ("lowest_index", "none"))}, ()))),
    "limits": ("map", ("either", (("num", -1e300, 1e300, False), ("str", None)))),
}, ())

STIMULUS = ("obj", {
    "steps": ("int", 1, 2**63),
    "trials": ("list", ("obj", {
        "label": ("either", (("str", None), ("int", -2**63, 2**63), ("null",))),
        "spike_times": ("map", ("list", ("list", ("num", 0.0, 1e300, False))))}, ("label",))),
    "reference_decisions": ("list", ("int", -1, "max_population_size")),
}, ("reference_decisions",))


def limits_block(limits):
    """The ``limits`` block network.json carries (informative): sPyNNaker's ranges but the weight's bits."""
    return {k: v for k, v in limits.items() if k != "weight_bits"}


# ---- reading ---------------------------------------------------------------------------------------------------

def bundle_file(root, rel):
    """``root/rel`` as a regular file inside the bundle ``root``: no part of it a symlink."""
    path = root
    for part in rel.split("/"):
        path = os.path.join(path, part)
        try:
            file_stat = os.lstat(path)
        except OSError as e:
            raise DataError(f"{rel}: cannot be read ({e.strerror})") from None
        if stat.S_ISLNK(file_stat.st_mode):
            raise DataError(f"{rel}: {os.path.relpath(path, root)} is a symlink; the bundle's files must be regular "
                            f"files inside it")
    if not stat.S_ISREG(file_stat.st_mode):
        raise DataError(f"{rel}: not a regular file")
    return path


def read_data(root, rel):
    """Parse ``root/rel``: a regular file of at most MAX_FILE_BYTES, UTF-8, nested at most MAX_DEPTH deep, strict
    JSON (no NaN or Infinity, no field twice, no integer longer than MAX_INT_DIGITS digits)."""
    path = bundle_file(root, rel)
    size = os.lstat(path).st_size
    if size > MAX_FILE_BYTES:
        raise DataError(f"{rel}: {size} bytes, more than the {MAX_FILE_BYTES} a data file may have")
    with open(path, "rb") as f:
        data = f.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise DataError(f"{rel}: more than the {MAX_FILE_BYTES} bytes a data file may have")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise DataError(f"{rel}: not UTF-8 (byte 0x{data[e.start]:02x} at offset {e.start})") from None
    depth = json_nesting(text)
    if depth > MAX_DEPTH:
        raise DataError(f"{rel}: nested {depth} levels deep, at most {MAX_DEPTH}")
    return strict_json(text, rel, DataError, MAX_INT_DIGITS, DATA_WORDS), size


# ---- what the schema cannot say: names, indices, delays, spike times ------------------------------------------

def _names(known):
    shown = ", ".join(repr(n) for n in list(known)[:8])
    return shown + (", ..." if len(known) > 8 else "")


def _ref(name, known, where, what):
    if name not in known:
        raise DataError(f"{where} = {show(name)}: no such {what} (known: {_names(known)})")


def _steps(x, dt):
    """``x`` ms as whole steps of ``dt`` ms, or None."""
    s = x / dt
    k = round(s)
    return int(k) if abs(s - k) <= WHOLE * max(1.0, abs(s)) else None


def _conform_file(data, spec, rel, limits):
    try:
        conform(data, spec, "", limits)
    except DataError as e:
        raise DataError(f"{rel}: {e}") from None


def check_network(net, limits, rel=NETWORK_FILE):
    """network.json against the schema, the limits, and itself (names, indices, delays); then the alpha bound."""
    _conform_file(net, NETWORK, rel, limits)
    expected = limits_block(limits)
    block = net["limits"]
    for k in set(block) | set(expected):
        if block.get(k) != expected.get(k):
            raise DataError(f"{rel}: limits.{k} = {show(block.get(k))}, but the script's own limit is "
                            f"{show(expected.get(k))} (the limits block is informative: sPyNNaker's ranges are "
                            f"the script's constants)")
    sizes, pops = {}, {}
    for group in ("populations", "inputs"):
        for i, p in enumerate(net[group]):
            if p["name"] in sizes:
                raise DataError(f"{rel}: {group}[{i}].name = {show(p['name'])}: a second population of that name")
            sizes[p["name"]] = p["size"]
            if group == "populations":
                pops[p["name"]] = p["size"]
    for i, p in enumerate(net["populations"]):
        for k, v in p["params"].items():
            if isinstance(v, list) and len(v) != p["size"]:
                raise DataError(f"{rel}: populations[{i}].params.{k}: {len(v)} values for {p['size']} neurons "
                                f"(population {p['name']!r})")
    dt, names = net["dt_ms"], [pr["name"] for pr in net["projections"]]
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise DataError(f"{rel}: projections: two projections named {show(dup)}")
    for i, pr in enumerate(net["projections"]):
        at = f"{rel}: projections[{i}]"
        _ref(pr["pre"], sizes, f"{at}.pre", "population or input")
        _ref(pr["post"], pops, f"{at}.post", "population (a projection ends on a population, not an input)")
        if "tail_of" in pr:
            _ref(pr["tail_of"], names, f"{at}.tail_of", "projection")
        n_pre, n_post = sizes[pr["pre"]], pops[pr["post"]]
        for k, (a, b, _, d) in enumerate(pr["connections"]):
            if a >= n_pre:
                raise DataError(f"{at}.connections[{k}][0] (pre) = {a}: outside 0..{n_pre - 1} (projection "
                                f"{pr['name']!r}: {pr['pre']!r} has {n_pre} neurons)")
            if b >= n_post:
                raise DataError(f"{at}.connections[{k}][1] (post) = {b}: outside 0..{n_post - 1} (projection "
                                f"{pr['name']!r}: {pr['post']!r} has {n_post} neurons)")
            s = _steps(d, dt)
            if s is None or not 1 <= s <= limits["max_delay_steps"]:
                raise DataError(f"{at}.connections[{k}][3] (delay ms) = {show(d)}: not 1..{limits['max_delay_steps']}"
                                f" whole steps of {dt:g} ms (projection {pr['name']!r}, {a} -> {b})")
    for i, r in enumerate(net["resets"]):
        _ref(r["population"], pops, f"{rel}: resets[{i}].population", "population")
    if net["readout"] is not None:
        _ref(net["readout"]["population"], pops, f"{rel}: readout.population", "population")
    check_alpha(net, limits, rel)


def check_alpha(net, limits, rel=NETWORK_FILE):
    """sPyNNaker's IF_curr_exp forms alpha = I tau_m / cm + v_rest in s16.15 (lif_neuron_closed_form): refuse a
    neuron whose largest current can overflow it. Per receptor, the current is at most the summed |w| of the
    neuron's incoming synapses times tau_syn / dt (each synapse delivers once per step at most; sPyNNaker's
    exponential synapse adds w (tau_syn / dt)(1 - decay) and decays by decay each step), plus i_offset; V before
    a step lies between min(alpha, v_reset, 0) and max(v_thresh, v_reset, 0). The bound rankorder's export checks
    (alpha_bound.alpha_bounds)."""
    top, dt = limits["max_abs_parameter"], net["dt_ms"]
    summed = {}
    for pr in net["projections"]:
        for pre, post, w, d in pr["connections"]:
            key = (pr["post"], pr["receptor"], post)
            summed[key] = summed.get(key, 0.0) + abs(w)
    for p in net["populations"]:
        q = p["params"]
        for j in range(p["size"]):
            at = {k: (v[j] if isinstance(v, list) else v) for k, v in q.items()}
            cur = {}
            for r, tau in (("excitatory", at["tau_syn_E"]), ("inhibitory", at["tau_syn_I"])):
                cur[r] = summed.get((p["name"], r, j), 0.0) * tau / dt + 2.0 ** -14 / -math.expm1(-dt / tau)
            r_m = at["tau_m"] / at["cm"]
            hi, lo = at["i_offset"] + cur["excitatory"], at["i_offset"] - cur["inhibitory"]
            a_hi, a_lo = hi * r_m + at["v_rest"], lo * r_m + at["v_rest"]
            v_lo, v_hi = min(a_lo, at["v_reset"], 0.0), max(at["v_thresh"], at["v_reset"], 0.0)
            for r, c, a, dv in (("excitatory", hi, a_hi, a_hi - v_lo), ("inhibitory", lo, a_lo, a_lo - v_hi)):
                if not max(cur[r], abs(c), abs(a), abs(dv)) < top:
                    raise DataError(f"{rel}: population {p['name']!r} neuron {j} {r}: current up to {c:g} nA x "
                                    f"tau_m/cm {r_m:g} gives alpha = {a:g} mV (alpha - V up to {dv:g} mV), outside "
                                    f"s16.15's range (|x| < {top})")


def check_stimulus(stim, net, limits, rel=STIMULUS_FILE):
    """stimulus.json against the schema and the network: inputs by name, one train per neuron, each strictly
    increasing whole steps within the run (from step max(t0, 1) to before steps + t0); reference decisions one
    per trial."""
    _conform_file(stim, STIMULUS, rel, limits)
    sizes = {i["name"]: i["size"] for i in net["inputs"]}
    dt, t0, steps = net["dt_ms"], net["t0"], stim["steps"]
    first, end = max(t0, 1), steps + t0
    if not stim["trials"]:
        raise DataError(f"{rel}: trials = []: no trial to run")
    for b, trial in enumerate(stim["trials"]):
        for name, trains in trial["spike_times"].items():
            at = f"{rel}: trials[{b}].spike_times.{name}"
            _ref(name, sizes, at, "input")
            if len(trains) != sizes[name]:
                raise DataError(f"{at}: {len(trains)} spike trains for input {name!r} of {sizes[name]} neurons")
            for n, train in enumerate(trains):
                last = None
                for k, t in enumerate(train):
                    s = _steps(t, dt)
                    if s is None or not first <= s < end or (last is not None and s <= last):
                        raise DataError(f"{at}[{n}][{k}] = {show(t)}: spike times must be strictly increasing "
                                        f"whole steps of {dt:g} ms, {first * dt:g} to {(end - 1) * dt:g} ms "
                                        f"(steps {first}..{end - 1})")
                    last = s
    ref = stim.get("reference_decisions")
    if ref is not None:
        if len(ref) != len(stim["trials"]):
            raise DataError(f"{rel}: reference_decisions: {len(ref)} decisions for {len(stim['trials'])} trials")
        ro = net["readout"]
        if ro is None:
            raise DataError(f"{rel}: reference_decisions given, but {NETWORK_FILE} has no readout")
        classes = {p["name"]: p["size"] for p in net["populations"]}[ro["population"]]
        for b, c in enumerate(ref):
            if c >= classes:
                raise DataError(f"{rel}: reference_decisions[{b}] = {c}: outside -1..{classes - 1} (readout "
                                f"{ro['population']!r} has {classes} neurons)")


# ---- the run's cost --------------------------------------------------------------------------------------------

def estimate(net, stim, trials, data_bytes):
    """What a run of ``trials`` trials costs: the trial's steps (``steps``, and ``run_steps`` with the t0 + 1 steps
    around them), neuron-steps, and an estimate of the memory (bytes) at its largest."""
    neurons = sum(p["size"] for p in net["populations"] + net["inputs"])
    recorded = sum(p["size"] for p in net["populations"])
    synapses = sum(len(pr["connections"]) for pr in net["projections"])
    run = stim["steps"] + net["t0"] + 1
    memory = (JSON_EXPANSION * data_bytes + BYTES_PER_SYNAPSE * synapses + BYTES_PER_NEURON * neurons
              + BYTES_PER_RECORDED_SPIKE * recorded * run)
    return {"steps": stim["steps"], "run_steps": run, "neurons": neurons, "synapses": synapses, "trials": trials,
            "neuron_steps": neurons * run * trials, "memory_bytes": memory}


def _human(n):
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000


def check_cost(cost, max_steps, rel=STIMULUS_FILE):
    """Refuse a run past the budget: more than ``max_steps`` steps a trial, or more than MEMORY_BUDGET_BYTES."""
    said = (f"{cost['run_steps']} steps x {cost['neurons']} neurons x {cost['trials']} trial(s) = "
            f"{cost['neuron_steps']:.3g} neuron-steps, and about {_human(cost['memory_bytes'])} of memory")
    if cost["steps"] > max_steps:
        raise DataError(f"{rel}: steps = {cost['steps']}: the run would be {said}; past the budget of {max_steps} "
                        f"steps a trial (--max-steps raises it)")
    if cost["memory_bytes"] > MEMORY_BUDGET_BYTES:
        raise DataError(f"{rel}: steps = {cost['steps']}: the run would be {said}; past the memory budget of "
                        f"{_human(MEMORY_BUDGET_BYTES)}")


def load(root, limits):
    """Read and check the bundle's two data files: (network, stimulus, their size in bytes)."""
    net, a = read_data(root, NETWORK_FILE)
    check_network(net, limits)
    stim, b = read_data(root, STIMULUS_FILE)
    check_stimulus(stim, net, limits)
    return net, stim, a + b
