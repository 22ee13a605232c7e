"""The Loihi 2 bundle's check, with Python alone: every file a regular file in the bundle, the manifest's size and
nesting bounded before parsing, the whole manifest validated against a schema before any field is used, then the
cross-field checks and every file's sha256. Nothing of the bundle is imported.

Two callers: ``rankorder check`` (``checking.py``) with rankorder's format table, and the bundle's ``load_bundle.py``,
into which export writes this file (below the marker line) and the table (``FIELDS``): ``bundle.loader_source``.
"""

from __future__ import annotations

# --- load_bundle.py holds this file from here on ---
import errno
import hashlib
import os
import re
import stat
from pathlib import Path

from rankorder.strict_json import json_nesting, strict_json

FORMAT = "rankorder/loihi2-bundle"
VERSION = 4
FILES = ("load_bundle.py", "lava_graph.py", "resources.json")
MAX_BYTES = 1 << 31      # a file of the bundle
MAX_DEPTH = 16           # JSON nesting (the manifest needs 6)
MAX_DIGITS = 24          # an integer literal
#: Loihi 2's formats, name -> (bits, signed, lo, hi, what): rankorder.fixed_point.formats.FIELDS, which export
#: writes out here in place of the import (rankorder/deploy/loihi2/bundle.py, loader_source)
from rankorder.fixed_point.formats import FIELDS


class BundleError(Exception):
    pass


def read(bundle, name: str, limit: int = MAX_BYTES) -> bytes:
    """``bundle/name`` as bytes, if it is a regular file of at most ``limit`` bytes, not a symbolic link."""
    try:
        fd = os.open(Path(bundle) / name, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError as e:
        if e.errno in (errno.ELOOP, errno.EMLINK):
            raise BundleError(f"{name}: a symbolic link; every file of a bundle must be a regular file in it") from None
        raise BundleError(f"{name}: cannot be read ({e.strerror})") from None
    with os.fdopen(fd, "rb") as f:
        file_stat = os.fstat(f.fileno())
        if not stat.S_ISREG(file_stat.st_mode):
            raise BundleError(f"{name}: not a regular file")
        data = f.read(limit + 1)
        if max(file_stat.st_size, len(data)) > limit:
            raise BundleError(f"{name}: {max(file_stat.st_size, len(data))} bytes, more than {limit}")
        return data


def _no_links(bundle: Path) -> None:
    try:
        with os.scandir(bundle) as it:
            entries = sorted(it, key=lambda e: e.name)
    except OSError as e:
        raise BundleError(f"{bundle}: not a readable directory ({e.strerror})") from None
    for e in entries:
        if e.is_symlink():
            raise BundleError(f"{e.name}: a symbolic link; every file of a bundle must be a regular file in it")


#: the strict JSON reader's words for the bundle's files
WORDS = {"digits": "{where}: an integer of {length} digits (at most {limit})",
         "infinite": "{where}: {text} is not a finite number", "constant": "{where}: {text} is not a finite number",
         "duplicate": "{where}: field {key!r} given twice in one object", "invalid": "{where}: not JSON ({error})",
         "deep": "{where}: not JSON ({error})"}


def parse(data: bytes, name: str = "manifest.json"):
    """Strict JSON: UTF-8, nesting at most MAX_DEPTH (counted before parsing), no NaN or Infinity, no field twice."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise BundleError(f"{name}: not UTF-8 (byte {e.start})") from None
    if json_nesting(text) > MAX_DEPTH:
        raise BundleError(f"{name}: nested deeper than {MAX_DEPTH} levels")
    return strict_json(text, name, BundleError, MAX_DIGITS, WORDS)


# The schema: a dict is an object with exactly these fields; [s] a list of s; ("map", s) names -> s;
# ("opt", s) null or s; ("int", field) an integer in FIELDS[field]'s range (field None: any integer, "nat": >= 0);
# "num" a finite number, "pos" a positive one; "str", "bool".
LEARNING = {"dw": "str", "x1_impulse": ("int", "trace_impulse"), "x1_tau": ("int", "trace_tau"),
            "y1_impulse": ("int", "trace_impulse"), "y1_tau": ("int", "trace_tau"), "rng_seed": ("int", "rng_seed"),
            "w_max": ("int", "learned_weights")}
POPULATION = {"name": "str", "size": ("int", "size"), "process": "str", "du": ("int", "du"), "dv": ("int", "dv"),
              "vth": ("int", "vth"), "bias_mant": [("int", "bias_mant")], "bias_exp": [("int", "bias_exp")],
              "reset_interval": ("int", "nat"), "reset_offset": ("int", "nat"), "refractory": ("int", "nat")}
BIAS = {"bias_mant": [("int", "bias_mant")], "bias_exp": [("int", "bias_exp")]}
#: the training schedule: each phase's run-time biases (population -> per-neuron mantissa and exponent; the others
#: keep their own), and the phase of each training trial, in order
TRAINING = {"phases": [{"name": "str", "bias": ("map", BIAS)}], "order": [("int", "nat")]}
PROJECTION = {"name": "str", "pre": "str", "post": "str", "process": "str", "delay": ("int", "delay"),
              "weight_exp": ("int", "weight_exp"), "weights": [[("int", "weights")]], "learning": ("opt", LEARNING)}
MANIFEST = {"format": "str", "version": ("int", None), "network": "str", "dt": "pos", "source": ("opt", "str"),
            "trained_weights": "bool",
            "graph": {"precision": "str", "inputs": [{"name": "str", "size": ("int", "size")}],
                      "populations": [POPULATION], "projections": [PROJECTION]},
            "voltage_scale": ("map", "pos"), "weight_gain": ("map", "pos"),
            "stdp": ("map", {k: "num" for k in ("A_plus", "A_minus", "tau_plus", "tau_minus", "w_min", "w_max")}),
            "readout": ("opt", {"population": "str", "rule": "str", "tie": "str"}),
            "training": ("opt", TRAINING),
            "quantisation_errors": [{"kind": "str", "name": "str", "parameter": "str", "value": "num",
                                     "max_abs_error": "num", "max_rel_error": "num"}],
            "files": ("map", "str")}
KINDS = {"str": (str, "a string"), "bool": (bool, "true or false"), "num": ((int, float), "a number"),
         "pos": ((int, float), "a positive number")}


def _name(v) -> str:
    return f" {v['name']!r}" if isinstance(v, dict) and isinstance(v.get("name"), str) else ""


def validate(value, schema, where: str, fields: dict, name: str = "manifest.json") -> None:
    """``value`` against ``schema``; a BundleError naming the place and the value."""
    def bad(msg):
        raise BundleError(f"{name}: {where} = {_short(value)}: {msg}")
    if isinstance(schema, dict):
        if not isinstance(value, dict):
            bad(f"expected an object with fields {sorted(schema)}")
        for k in schema:
            if k not in value:
                raise BundleError(f"{name}: {where}.{k}: missing" if where else f"{name}: field {k!r}: missing")
        for k in value:
            if k not in schema:
                raise BundleError(f"{name}: {where + '.' if where else ''}{k}: unknown field")
        for k, s in schema.items():
            validate(value[k], s, f"{where}.{k}" if where else k, fields, name)
    elif isinstance(schema, list):
        if not isinstance(value, list):
            bad("expected a list")
        if isinstance(schema[0], tuple) and schema[0][0] == "int" and all(type(v) is int for v in value):
            f = fields.get(schema[0][1])  # a list of integers, in one pass (a weight row)
            if schema[0][1] is None or not value or f is not None and f[2] <= min(value) and max(value) <= f[3]:
                return
        for i, v in enumerate(value):
            validate(v, schema[0], f"{where}[{i}]{_name(v)}", fields, name)
    elif schema[0] == "map":
        if not isinstance(value, dict):
            bad("expected an object of names")
        for k, v in value.items():
            validate(v, schema[1], f"{where}[{k!r}]", fields, name)
    elif schema[0] == "opt":
        if value is not None:
            validate(value, schema[1], where, fields, name)
    elif schema[0] == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            bad(f"{fields[schema[1]][4] + ' ' if schema[1] in fields else ''}must be an integer")
        if schema[1] == "nat" and value < 0:
            bad("must be >= 0")
        if schema[1] in fields and not fields[schema[1]][2] <= value <= fields[schema[1]][3]:
            int_in(where, value, fields[schema[1]][2], fields[schema[1]][3], fields[schema[1]][4])
    else:
        kind, what = KINDS[schema]
        if isinstance(value, bool) != (schema == "bool") or not isinstance(value, kind):
            bad(f"expected {what}")
        if schema == "pos" and not value > 0:
            bad("must be > 0")


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."


def int_in(where: str, value, lo: int, hi: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise BundleError(f"manifest.json: {where} = {_short(value)}: {what} must be an integer")
    if not lo <= value <= hi:
        raise BundleError(f"manifest.json: {where} = {value}: outside {what} {lo}..{hi}")
    return value


def _matrix(where: str, values: list, shape: tuple, lo: int, hi: int, what: str) -> None:
    """A list of ``shape[0]`` lists of ``shape[1]`` integers in lo..hi (types already validated)."""
    if len(values) != shape[0]:
        raise BundleError(f"manifest.json: {where}: {len(values)} entries, expected {shape[0]}")
    for i, row in enumerate(values):
        if len(row) != shape[1]:
            raise BundleError(f"manifest.json: {where}[{i}]: {len(row)} entries, expected {shape[1]}")
        if row and not lo <= min(row) <= max(row) <= hi:
            j = next(j for j, v in enumerate(row) if not lo <= v <= hi)
            int_in(f"{where}[{i}][{j}]", row[j], lo, hi, what)


DW_TERM = re.compile(r"\((-?\d{1,3})\) \* 2 \^ (-?\d{1,3}) \* (x1 \* y0|y1 \* x0)")


def _dw(where: str, dw: str, fields: dict) -> None:
    """A rule rankorder writes: '0 * x0', or potentiation and/or depression terms '(m) * 2 ^ k * x1 * y0'."""
    terms = [] if dw == "0 * x0" else [DW_TERM.fullmatch(t) for t in dw.split(" + ")]
    if dw != "0 * x0" and (None in terms or len(terms) > 2 or len({t.group(3) for t in terms}) < len(terms)):
        raise BundleError(f"manifest.json: {where} = {_short(dw)}: not a learning rule of this bundle format ('0 * x0' "
                          f"or '(m) * 2 ^ k * x1 * y0 + (-m) * 2 ^ k * y1 * x0')")
    for t in terms:
        m = int_in(f"{where} mantissa", int(t.group(1)), *fields["dw_mantissa"][2:])
        int_in(f"{where} exponent", int(t.group(2)), *fields["dw_exponent"][2:])
        if (m > 0) != (t.group(3) == "x1 * y0") or m == 0:
            raise BundleError(f"manifest.json: {where} = {_short(dw)}: potentiation (x1 * y0) takes a positive "
                              f"mantissa, depression (y1 * x0) a negative one")


def _one_sign(where: str, rows: list) -> None:
    """A stock Dense holds 8-bit magnitudes and one sign (its sign mode): a matrix of both signs is refused."""
    lo = min((min(r) for r in rows if r), default=0)
    hi = max((max(r) for r in rows if r), default=0)
    if lo < 0 < hi:
        i, j = next((i, j) for i, r in enumerate(rows) for j, v in enumerate(r) if v < 0)
        raise BundleError(f"manifest.json: {where}[{i}][{j}] = {rows[i][j]}: mixed signs (largest {hi}); a stock "
                          f"Dense's 8-bit mantissas take one sign per projection")


def _amplitudes(where: str, pr: dict, m: dict) -> None:
    """Each term of ``dw`` carries its STDP amplitude: m 2^k times the trace impulse, in mantissa steps over the
    projection's weight gain, is the manifest's A_plus (A_minus) within the error its quantisation report gives."""
    learn, name = pr["learning"], pr["name"]
    terms = {t.group(3): t for t in (DW_TERM.fullmatch(x) for x in learn["dw"].split(" + ")) if t}
    err = {e["parameter"]: e["max_abs_error"] for e in m["quantisation_errors"]
           if e["kind"] == "projection" and e["name"] == name}
    for dep, key, impulse in (("x1 * y0", "A_plus", "x1_impulse"), ("y1 * x0", "A_minus", "y1_impulse")):
        a = m["stdp"][name][key]
        t = terms.get(dep)
        got = 0.0 if t is None else abs(int(t.group(1))) * 2.0 ** int(t.group(2)) * learn[impulse] / \
            m["weight_gain"][name]
        if abs(got - a) > err.get(key, 0.0) * (1 + 1e-9) + 1e-12 * abs(a):
            raise BundleError(f"manifest.json: {where} = {_short(learn['dw'])}: its {dep} term gives {key} = "
                              f"{got:.6g} with {impulse} {learn[impulse]}, but stdp[{name!r}].{key} = {a:g} "
                              f"(quantisation error {err.get(key, 0.0):.3g})")


def _training(t: dict, sizes: dict, pops: list) -> None:
    """The training schedule: every phase's biases on existing populations, one per neuron; the order's phases."""
    if not t["phases"] or not t["order"]:
        raise BundleError("manifest.json: training: needs at least one phase and one trial in its order")
    for k, ph in enumerate(t["phases"]):
        for name, b in ph["bias"].items():
            where = f"training.phases[{k}] {ph['name']!r}.bias[{name!r}]"
            if name not in pops:
                raise BundleError(f"manifest.json: {where}: no such population")
            for key in ("bias_mant", "bias_exp"):
                if len(b[key]) != sizes[name]:
                    raise BundleError(f"manifest.json: {where}.{key}: {len(b[key])} entries, expected "
                                      f"{sizes[name]}")
    for k, ph in enumerate(t["order"]):
        if ph >= len(t["phases"]):
            raise BundleError(f"manifest.json: training.order[{k}] = {ph}: no such phase (there are "
                              f"{len(t['phases'])})")


def _unique(where: str, names: list) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise BundleError(f"manifest.json: {where}: the name {n!r} is given twice")
        seen.add(n)


def _cross(m: dict, fields: dict) -> None:
    """What the schema cannot say: names, references, shapes, ranges that depend on other fields."""
    if m["graph"]["precision"] != "fixed":
        raise BundleError("manifest.json: graph.precision must be 'fixed' (Loihi 2 runs fixed point)")
    g = m["graph"]
    _unique("graph (inputs and populations)", [i["name"] for i in g["inputs"]] + [p["name"] for p in g["populations"]])
    _unique("graph.projections", [pr["name"] for pr in g["projections"]])
    sizes = {i["name"]: i["size"] for i in g["inputs"]}
    for k, p in enumerate(g["populations"]):
        w = f"graph.populations[{k}] {p['name']!r}"
        n = sizes[p["name"]] = p["size"]
        for key in ("bias_mant", "bias_exp"):
            if len(p[key]) != n:
                raise BundleError(f"manifest.json: {w}.{key}: {len(p[key])} entries, expected {n}")
        if p["process"] not in ("LIF", "LIFReset"):
            raise BundleError(f"manifest.json: {w}.process = {_short(p['process'])}: expected 'LIF' or 'LIFReset' "
                              f"(fixed point has no LIFRefractory)")
        if p["process"] == "LIFReset":
            ri = int_in(f"{w}.reset_interval", p["reset_interval"], *fields["reset_interval"][2:])
            int_in(f"{w}.reset_offset", p["reset_offset"], 0, ri - 1, "LIFReset's reset offset")
        else:
            int_in(f"{w}.reset_interval", p["reset_interval"], 0, 0, "a LIF's reset interval (none)")
            int_in(f"{w}.reset_offset", p["reset_offset"], 0, 0, "a LIF's reset offset (none)")
        int_in(f"{w}.refractory", p["refractory"], 0, 0, "a fixed-point refractory period (none)")
    pops = [p["name"] for p in g["populations"]]
    for k, pr in enumerate(g["projections"]):
        w = f"graph.projections[{k}] {pr['name']!r}"
        for end in ("pre", "post"):
            if pr[end] not in (sizes if end == "pre" else pops):
                raise BundleError(f"manifest.json: {w}.{end} = {_short(pr[end])}: no such population")
        learn = pr["learning"]
        wf = fields["learned_weights" if learn else "weights"]
        _matrix(f"{w}.weights", pr["weights"], (sizes[pr["post"]], sizes[pr["pre"]]), wf[2], wf[3], wf[4])
        _one_sign(f"{w}.weights", pr["weights"])
        want = "LearningDense" if learn else "Dense" if pr["delay"] == 1 else "DelayDense"
        if pr["process"] != want:
            raise BundleError(f"manifest.json: {w}.process = {_short(pr['process'])}, expected {want!r}")
        if learn:
            if pr["delay"] != 1:
                raise BundleError(f"manifest.json: {w}.delay = {pr['delay']}: LearningDense has no delay (1 only)")
            _dw(f"{w}.learning.dw", learn["dw"], fields)
            if learn["w_max"] != fields["learned_weights"][3]:
                raise BundleError(f"manifest.json: {w}.learning.w_max = {learn['w_max']}: the stock LearningDense "
                                  f"saturates learned mantissas at {fields['learned_weights'][3]} only, so a lower "
                                  f"bound would not be enforced on chip")
    plastic = sorted(pr["name"] for pr in g["projections"] if pr["learning"])
    for key, want in (("voltage_scale", pops), ("weight_gain", [pr["name"] for pr in g["projections"]]),
                      ("stdp", plastic)):
        if sorted(m[key]) != sorted(want):
            raise BundleError(f"manifest.json: {key} names {sorted(m[key])}, expected {sorted(want)}")
    for k, pr in enumerate(g["projections"]):
        if pr["learning"]:
            _amplitudes(f"graph.projections[{k}] {pr['name']!r}.learning.dw", pr, m)
    if m["training"] is not None:
        _training(m["training"], sizes, pops)
    if m["readout"] is not None and m["readout"]["population"] not in pops:
        raise BundleError(f"manifest.json: readout.population = {_short(m['readout']['population'])}: no such "
                          f"population")
    if sorted(m["files"]) != sorted(FILES):
        raise BundleError(f"manifest.json: files = {sorted(m['files'])}, expected a sha256 for each of {list(FILES)}")


def check(bundle, fields: dict | None = None, digests: dict | None = None) -> dict:
    """The manifest, every file's sha256 and every value against Loihi 2's limits (``fields``: this file's
    ``FIELDS`` unless given); raises BundleError. Nothing of the bundle is imported. ``digests``, if given, gets
    the sha256 of every file read, manifest.json's too."""
    fields = FIELDS if fields is None else fields
    bundle = Path(bundle)
    _no_links(bundle)
    data = read(bundle, "manifest.json")
    m = parse(data)
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        raise BundleError(f"manifest.json: format = {_short(m.get('format') if isinstance(m, dict) else m)}, "
                          f"expected {FORMAT!r}")
    if m.get("version") != VERSION:
        raise BundleError(f"manifest.json: version = {_short(m.get('version'))}, this loader reads version {VERSION}")
    validate(m, MANIFEST, "", fields)
    _cross(m, fields)
    got = {"manifest.json": hashlib.sha256(data).hexdigest()}
    for name, digest in m["files"].items():
        got[name] = hashlib.sha256(read(bundle, name)).hexdigest()
        if got[name] != digest:
            raise BundleError(f"{name}: sha256 {got[name]} differs from manifest.json files[{name!r}]")
    if digests is not None:
        digests.update(got)
    return m
