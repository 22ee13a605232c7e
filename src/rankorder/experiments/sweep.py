"""``rankorder sweep CONFIG``: grids of prediction points on dask.distributed, resumable.

A config (TOML or JSON) lists grid entries; every list-valued key of an
entry other than ``methods`` is a grid axis, and the entry expands to the
cartesian product. One *task* is (point, seed); its result is written
atomically to ``OUT/cache/<point key>/seed-<n>.json`` by the worker that
computed it. Before submitting, the runner skips every task whose file
exists, so a sweep that was killed resumes where it stopped and recomputes
nothing already done. At the end ``OUT/summary.json`` and ``summary.md``
aggregate every point (mean and 95 % CI over its seeds). Format in
docs/tasks.md.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import sys
from pathlib import Path

from rankorder import io
from rankorder import validation as check
from rankorder.budget import bounded, check_task_params
from rankorder.cluster import client as cluster_client
from rankorder.errors import reading
from rankorder.experiments import methods as M
from rankorder.experiments import predictions as P
from rankorder.experiments import progress
from rankorder.experiments.common import Options, markdown_table

ENTRY_KEYS = {"prediction", "task", "methods", "value", "params", "timing"}


CONFIG_KEYS = {"grid", "seeds"}


def load_config(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise check.RankorderError(f"CONFIG must be a file, got {str(path)!r}")
    if path.suffix not in (".json", ".toml"):
        raise check.RankorderError(f"CONFIG must end in .toml or .json, got {str(path)!r}")
    if path.suffix == ".json":
        return io.read_json(path, "CONFIG")
    try:
        import tomllib  # type: ignore[import-not-found]
    except ModuleNotFoundError:
        import tomli as tomllib
    text = io.read_text(path, "CONFIG")
    with reading("CONFIG", path):
        return tomllib.loads(text)


def _seeds(cfg: dict) -> list[int]:
    s = cfg.get("seeds", 10)
    if isinstance(s, list):
        if not s:
            raise check.RankorderError("seeds must be a count or a non-empty list of seeds, got []")
        bounded(len(s), "seeds")
        for x in s:
            bounded(check.count(x, "seeds", minimum=0), "seed")
        return sorted(set(int(x) for x in s))
    return list(range(bounded(check.count(s, "seeds"), "seeds")))


def _check_value(pred: str, value, params: "P.TaskParams", where: str):
    """The point's ``value`` as the worker will read it: h1's k (an integer, 2 .. contacts), h2's sigma."""
    if pred == "h1":
        k = check.count(value, f"{where}: value (k)", minimum=2)
        if k > params.contacts:
            raise check.RankorderError(f"{where}: value (k) must be <= contacts ({params.contacts}), got {k}")
        return k
    if pred == "h2":
        return check.in_range(value, f"{where}: value (sigma)", 0.0, float("inf"), hi_open=True)
    if value is not None:
        raise check.RankorderError(f"{where}: {pred} takes no value, got {value!r}")
    return None


def expand(cfg: dict) -> list[dict]:
    """Every grid point of the config, each a JSON-ready dict with a stable ``key``."""
    if not isinstance(cfg, dict) or not isinstance(cfg.get("grid"), list) or not cfg["grid"]:
        raise check.RankorderError("CONFIG must have a non-empty list 'grid' of entries")
    unknown = set(cfg) - CONFIG_KEYS
    if unknown:
        raise check.RankorderError(f"CONFIG: unknown key {sorted(unknown)[0]!r}; "
                                   f"known: {', '.join(sorted(CONFIG_KEYS))}")
    points = []
    for i, entry in enumerate(cfg["grid"]):
        if not isinstance(entry, dict):
            raise check.RankorderError(f"grid entry {i} must be a table, got {entry!r}")
        unknown = set(entry) - ENTRY_KEYS
        if unknown:
            raise check.RankorderError(f"grid entry {i}: unknown key {sorted(unknown)[0]!r}; "
                                       f"known: {', '.join(sorted(ENTRY_KEYS))}")
        for key in ("prediction", "task"):
            if key not in entry:
                raise check.RankorderError(f"grid entry {i} must name its {key}")
        axes = {k: v for k, v in entry.items() if k not in ("methods", "params")}
        params = entry.get("params", {})
        if not isinstance(params, dict):
            raise check.RankorderError(f"grid entry {i}: params must be a table, got {params!r}")
        axes.update({f"params.{k}": v for k, v in params.items()})
        names = list(axes)
        grids = [v if isinstance(v, list) else [v] for v in axes.values()]
        methods = M.method_list(entry.get("methods", list(M.DEFAULT_METHODS)), f"grid entry {i}: methods")
        for combo in itertools.product(*grids):
            d = dict(zip(names, combo))
            pred = P.check_prediction(d.pop("prediction"))
            task = P.check_task(d.pop("task"))
            value = d.pop("value", None)
            if value is None and pred != "h3":
                raise check.RankorderError(f"grid entry {i}: {pred} needs a value ({P.VALUE_NAME[pred]})")
            timing = d.pop("timing", "relative")
            prm = {k[len("params."):]: v for k, v in d.items()}
            tp = P.TaskParams.from_dict(prm).for_task(task)
            check_task_params(tp, f"grid entry {i}:")
            _check_value(pred, value, tp, f"grid entry {i}")  # now, not on a worker
            Options(timing=timing)
            point = {"prediction": pred, "task": task, "methods": methods, "value": value, "timing": timing,
                     "params": prm}
            point["key"] = hashlib.sha1(json.dumps(point, sort_keys=True).encode()).hexdigest()[:16]
            points.append(point)
    return points


def cache_file(out: Path, point: dict, seed: int) -> Path:
    return Path(out) / "cache" / point["key"] / f"seed-{seed}.json"


def _read_cached(out: Path, point: dict, seed: int) -> dict | None:
    """The cached result of (point, seed), or None when missing or unreadable (then it is recomputed)."""
    path = cache_file(out, point, seed)
    if not path.exists():
        return None
    try:
        entry = io.read_json(path, "sweep cache entry")
        if not (isinstance(entry, dict) and entry.get("point") == point and entry.get("seed") == seed
                and isinstance(entry.get("result"), dict) and all(m in entry["result"] for m in point["methods"])):
            raise check.RankorderError(f"sweep cache entry {str(path)!r} is not the result of its point and seed")
        return entry["result"]
    except check.RankorderError as e:
        print(f"rankorder: warning: {e}; recomputing it", file=sys.stderr)
        path.unlink(missing_ok=True)
        return None


def _cached(out: Path, point: dict, seed: int) -> bool:
    return _read_cached(out, point, seed) is not None


def compute(point: dict, seed: int, out: str, fail: bool = False) -> str:
    """One task on a worker: evaluate, then write its cache file atomically. Returns the file's path."""
    if fail:
        raise RuntimeError(f"injected failure on point {point['key']} seed {seed}")
    res = P.evaluate(point["prediction"], point["task"], point["methods"], seed, point["value"], point["params"],
                     Options(seed=seed, timing=point["timing"]))
    path = cache_file(Path(out), point, seed)
    io.write_json(path, {"point": point, "seed": seed, "result": res})
    return str(path)


def run(config: str | Path | dict, out: str | Path, scheduler: str | None = None, workers: int = 2,
        show_progress: bool = False, fail_on: set | None = None) -> dict:
    """Run the sweep; returns ``{"total", "cached", "computed", "summary"}``.

    ``fail_on`` (tests) holds ``(key, seed)`` tasks that raise on the worker,
    standing in for a sweep interrupted part-way; finished tasks keep their files.
    """
    cfg = load_config(config) if not isinstance(config, dict) else config
    workers = check.count(workers, "workers")
    points, seeds = expand(cfg), _seeds(cfg)
    out = Path(out)
    for stale in (out / "cache").glob("*/.seed-*.tmp"):  # a write cut off by a kill
        stale.unlink(missing_ok=True)
    todo = [(p, s) for p in points for s in seeds if not _cached(out, p, s)]
    total = len(points) * len(seeds)
    computed = 0
    fail_on = fail_on or set()
    if todo:
        from distributed import as_completed

        client, cluster = cluster_client(scheduler, workers)
        futures: list = []
        try:
            futures = [client.submit(compute, p, s, str(out.resolve()), (p["key"], s) in fail_on,
                                     key=f"rankorder-{p['key']}-{s}", pure=False) for p, s in todo]
            with progress.bar("sweep", total, show_progress) as advance:
                advance(total - len(todo))
                error = None
                for f in as_completed(futures):
                    if f.status == "error":
                        error = error or f.exception()
                    else:
                        computed += 1
                    advance()
            if error is not None:
                raise error
        except KeyboardInterrupt:
            import logging

            logging.getLogger("distributed").setLevel(logging.CRITICAL)  # cancelled tasks are expected, not news
            client.cancel(futures)  # nothing keeps computing after Ctrl-C; finished tasks keep their files
            raise
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    summary = summarise(out, points, seeds)
    return {"total": total, "cached": total - len(todo), "computed": computed, "summary": summary}


def summarise(out: Path, points: list[dict], seeds: list[int]) -> dict:
    """Aggregate the cache files into ``summary.json`` and ``summary.md``."""
    rows, md = [], []
    columns = [m for m in M.METHODS if any(m in p["methods"] for p in points)]
    for p in points:
        runs = [_read_cached(out, p, s) for s in seeds]
        if any(r is None for r in runs):
            raise check.RankorderError(f"sweep cache of point {p['key']} changed while summarising; run again")
        stats = {m: {key: P.ci95([r[m][key] for r in runs]) for key in runs[0][m] if key not in ("confusion", "per_class")}
                 for m in p["methods"]}
        rows.append({"point": p, "seeds": seeds, "stats": stats})
        label = f"{p['prediction']} {p['task']}" + (f" {P.VALUE_NAME[p['prediction']]}={p['value']}"
                                                    if p["value"] is not None else "")
        label += "".join(f" {k}={v}" for k, v in sorted(p["params"].items()))
        if p["timing"] != "relative":
            label += f" timing={p['timing']}"
        md.append([label] + [P._fmt(stats[m]["accuracy"]) if m in stats else "-" for m in columns])
    summary = {"points": rows}
    io.write_json(out / "summary.json", summary)
    io.write_text(out / "summary.md", markdown_table(["point"] + columns, md)
                  + f"\nAccuracy, mean ± 95 % CI over seeds {seeds}.\n")
    return summary

