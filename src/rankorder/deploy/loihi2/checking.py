"""``rankorder check BUNDLE`` for a Loihi 2 bundle: rankorder's own code, schema and limits; nothing of the bundle
is imported or run.

- every file a regular file in the bundle (no symbolic link anywhere in it), read once, size bounded;
- manifest.json: the loader's schema and cross-field checks (``schema.check``, rankorder's copy) against
  rankorder's format table (``formats.FIELDS``), not the one written into the bundle's ``load_bundle.py``;
- ``load_bundle.py`` and ``lava_graph.py`` byte for byte what this rankorder writes, so the code a run would
  execute is rankorder's;
- resources.json: its shape, its populations those of the manifest, and its figures against rankorder's
  Loihi 2 limits (``limits.check_report``).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from rankorder import budget
from rankorder.deploy.loihi2.bundle import WRITTEN
from rankorder.deploy.loihi2 import limits
from rankorder.deploy.loihi2 import schema
from rankorder.errors import RankorderError
from rankorder.fixed_point.formats import FIELDS
from rankorder.io import JSON_EXPANSION

_NAT = ("int", "nat")
RESOURCES = {"populations": ("map", {k: _NAT for k in ("neurons", "synapses_in", "synaptic_memory_bytes", "max_fan_in",
                                                     "max_fan_in_bytes", "cores", "neurons_per_core",
                                                     "synaptic_memory_per_core_bytes")}),
             "total": {k: _NAT for k in ("neurons", "synapses", "synaptic_memory_bytes", "cores")},
             "limits": ("map", {"value": _NAT, "source": "str"}),
             "utilisation": ("map", "num")}


def _resources(bundle: Path, m: dict) -> dict:
    report = schema.parse(schema.read(bundle, "resources.json"), "resources.json")
    schema.validate(report, RESOURCES, "", FIELDS, "resources.json")
    sizes = {p["name"]: p["size"] for p in m["graph"]["populations"]}
    got = {n: r["neurons"] for n, r in report["populations"].items()}
    if got != sizes:
        raise schema.BundleError(f"resources.json: populations {got} are not the manifest's {sizes}")
    try:
        limits.check_report(report, limits.values())
    except RankorderError as e:
        raise schema.BundleError(f"resources.json: {e}") from None
    return report


def check_bundle(path) -> dict:
    """What the bundle holds (``manifest_sha256``, ``network``, ``populations``...), or a RankorderError naming the
    bundle, the file, the field and the value."""
    bundle = Path(path)
    try:
        if not bundle.is_dir():
            raise schema.BundleError("not a directory")
        for name in ("manifest.json", "resources.json"):  # parsed JSON takes memory: refused first if it cannot fit
            size = (bundle / name).lstat().st_size if (bundle / name).is_file() else 0
            budget.check(f"checking {name} of bundle {str(bundle)!r} ({budget.human(size)})", JSON_EXPANSION * size)
        digests = {}
        m = schema.check(bundle, fields=FIELDS, digests=digests)
        for name, source_of in WRITTEN.items():
            got, want = schema.read(bundle, name), source_of()
            if got != want:
                raise schema.BundleError(f"{name}: sha256 {hashlib.sha256(got).hexdigest()} is not that of the file "
                                         f"this rankorder writes ({hashlib.sha256(want).hexdigest()}); re-export the "
                                         f"bundle with this rankorder")
        report = _resources(bundle, m)
    except schema.BundleError as e:
        raise RankorderError(f"bundle {str(bundle)!r}: {e}") from None
    return {"bundle": str(bundle), "type": "loihi2", "manifest_sha256": digests["manifest.json"], "network": m["network"],
            "populations": len(m["graph"]["populations"]), "projections": len(m["graph"]["projections"]),
            "cores": report["total"]["cores"]}
