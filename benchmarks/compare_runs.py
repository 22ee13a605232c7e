"""Two network-experiment run directories side by side: decisions, test spikes, trained weights.

    PYTHONPATH=src python benchmarks/compare_runs.py A/traversal B/traversal --out benchmarks/results/X.json

For example the same ``rankorder experiment traversal ... --out`` run on two
backends: the per-trial decisions read from each run's test spikes
(``spikes.nix``) by the network's readout, whether the spike sets are equal,
and the largest difference of each trained plastic weight (``network.json``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from rankorder.backends.neo_io import read_runs  # noqa: E402
from rankorder.model import decide  # noqa: E402
from rankorder.runs import network_from  # noqa: E402


def _test(run_dir: Path):
    (s,) = read_runs(run_dir / "spikes.nix").values()
    return s


def decisions(net, s) -> np.ndarray:
    pop = net.readout.population
    raster = np.zeros((s.trials, s.steps, s.sizes[pop]), bool)
    x = s.spikes[pop]
    raster[x[:, 0], x[:, 1], x[:, 2]] = True
    return decide(raster, net.readout)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    ra, rb = Path(a.a), Path(a.b)
    na, nb = network_from(ra / "network.json"), network_from(rb / "network.json")
    sa, sb = _test(ra), _test(rb)
    da, db = decisions(na, sa), decisions(nb, sb)
    same = sa.spikes.keys() == sb.spikes.keys() and all(np.array_equal(sa.spikes[k], sb.spikes[k]) for k in sa.spikes)
    out = {"benchmark": "compare_runs", "a": str(ra), "b": str(rb),
           "backends": [json.loads((d / "run.json").read_text())["backend"] for d in (ra, rb)],
           "trials": int(sa.trials), "decisions_equal": int((da == db).sum()), "decisions_a": da.tolist(),
           "decisions_b": db.tolist(), "test_spikes_equal": bool(same),
           "max_weight_difference": {p.name: float(np.abs(p.weights - nb.projection(p.name).weights).max())
                                     for p in na.plastic_projections}}
    common.io.write_json(a.out, out)
    print(out)
    return out


if __name__ == "__main__":
    main()
