"""Monty's benchmark protocol for every arm, as Dask tasks; the summary is drawn from the tasks' records.

``--protocol 10distinctobj`` follows tbp.monty's ``randrot_noise_10distinctobj_surf_agent``:
ten distinct objects, supervised training at Monty's 14 ``rotations_all``
without noise, evaluation at random rotations (drawn per seed as Monty's
``RandomRotation`` draws them) with Monty's standard sensor noise. The
training-pose check (``base_config_10distinctobj_surf_agent``: stock
evaluated at the training rotations, no noise) guards the objects and
budgets. A noise sweep reruns seed 0 of every arm at further location-noise
levels, arm by arm.

Layout of ``OUT``: ``train-<training>/`` (Monty's saved model in
``pretrained/``), ``eval/<arm>/noise<level>/seed<s>/rot<r>/`` and
``training-pose/rot<r>/``, each with Monty's ``eval_stats.csv``, ``monty.log``
and ``done.json`` (the task's record: every episode, CPU and wall time);
``protocol.json``, ``table.md`` and ``monty.png``. Tasks with a ``done.json``
are reused, so an interrupted benchmark resumes and a rerun gives the same table.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

from rankorder import budget, io
from rankorder.errors import RankorderError
from rankorder.monty import diagnostics, meshes, summary, tasks

FULL = {"exploration_steps": 100, "max_eval_steps": 50}
QUICK = {"exploration_steps": 10, "max_eval_steps": 10}
STANDARD_NOISE = 0.002   # m: Monty's location noise (camera_surf_noise_raw1)
NOISE_LEVELS = (STANDARD_NOISE, 0.005, 0.01)


@dataclass
class Spec:
    objects: list[str]
    arms: list[str]
    seeds: int = 3
    train_rotations: int = 6           # the first N of Monty's rotations_all (its six cube faces)
    eval_rotations: int = 10           # random rotations per seed
    exploration_steps: int = FULL["exploration_steps"]
    max_eval_steps: int = FULL["max_eval_steps"]
    noise_levels: list[float] = field(default_factory=lambda: list(NOISE_LEVELS))
    training_pose: bool = True
    quick: bool = False


def spec(protocol: str, arms: list[str], seeds: int, quick: bool = False, objects: list[str] | None = None,
         rotations: int | None = None, eval_rotations: int | None = None, exploration_steps: int | None = None,
         max_eval_steps: int | None = None, noise_levels: list[float] | None = None) -> Spec:
    from rankorder.monty.run import ARMS

    if protocol != "10distinctobj":
        raise RankorderError(f"--protocol must be 10distinctobj, got {protocol!r}")
    bad = [a for a in arms if a not in ARMS]
    if bad or not arms:
        raise RankorderError(f"--arms: unknown arm {', '.join(bad) or '(none)'}; known: {', '.join(ARMS)}")
    arms = list(dict.fromkeys(["stock", *arms]))  # every comparison is against stock
    objects = list(objects or meshes.DISTINCT_10)
    if len(set(objects)) != len(objects):
        raise RankorderError(f"--objects: give distinct object names, got {','.join(objects)!r}")
    steps = dict(QUICK if quick else FULL)
    steps.update({k: v for k, v in (("exploration_steps", exploration_steps), ("max_eval_steps", max_eval_steps))
                  if v is not None})
    if min(steps.values()) < 3:
        raise RankorderError(f"steps must be >= 3, got {steps}")
    s = Spec(objects=objects, arms=arms, seeds=seeds, quick=quick, **steps,
             train_rotations=rotations if rotations is not None else (1 if quick else 6),
             eval_rotations=eval_rotations if eval_rotations is not None else (1 if quick else 10),
             noise_levels=list(noise_levels if noise_levels is not None else
                               ((STANDARD_NOISE, 0.01) if quick else NOISE_LEVELS)))
    if not 1 <= s.train_rotations <= 14:
        raise RankorderError(f"--rotations must be in 1..14, got {s.train_rotations}")
    if not 1 <= s.eval_rotations <= 100:
        raise RankorderError(f"--eval-rotations must be in 1..100, got {s.eval_rotations}")
    if seeds < 1:
        raise RankorderError(f"--seeds must be >= 1, got {seeds}")
    if not s.noise_levels or s.noise_levels[0] != STANDARD_NOISE or any(not 0 <= x < 0.1 for x in s.noise_levels):
        raise RankorderError(f"--noise-levels must start with Monty's {STANDARD_NOISE} m and lie in [0, 0.1), "
                             f"got {s.noise_levels}")
    return s


def plan(s: Spec, data_path: Path) -> list[dict]:
    """Every task of the benchmark, in priority order: trainings, the training-pose check, seeds, the sweep."""
    from rankorder.monty.run import ARMS, TRAININGS

    train_rot = tasks.rotations_all()[:s.train_rotations]
    common = {"data_path": str(data_path), "objects": s.objects, "exploration_steps": s.exploration_steps,
              "max_eval_steps": s.max_eval_steps}
    out = []
    for t in dict.fromkeys(ARMS[a].training for a in s.arms):
        out.append({**common, "kind": "train", "arm": TRAININGS[t], "training": t, "dir": f"train-{t}",
                    "rotations": train_rot, "rotation_index": list(range(len(train_rot))), "seed": 0,
                    "priority": 100})

    def evals(arm, seed, rotations, directory, noise, priority, group):
        for r, rot in enumerate(rotations):
            out.append({**common, "kind": "eval", "arm": arm, "dir": f"{directory}/rot{r}", "rotations": [rot],
                        "rotation_index": [r], "seed": seed, "noise": noise is not None,
                        "location_noise": noise or 0.0, "model": f"train-{ARMS[arm].training}/pretrained",
                        "priority": priority, "group": group})

    if s.training_pose:
        evals("stock", 0, train_rot, "training-pose", None, 90, "training_pose")
    for seed in range(s.seeds):
        for a in s.arms:
            evals(a, seed, tasks.eval_rotations(seed, s.eval_rotations), f"eval/{a}/noise{STANDARD_NOISE}/seed{seed}",
                  STANDARD_NOISE, 50 - seed, "protocol")
    for i, a in enumerate(s.arms):  # arm by arm, so that each arm's H2 verdict comes as soon as it can
        for level in s.noise_levels[1:]:
            evals(a, 0, tasks.eval_rotations(0, s.eval_rotations), f"eval/{a}/noise{level}/seed0", level, 50 - s.seeds - i,
                  f"noise{level}")
    return out


def run(s: Spec, out: Path, scheduler: str | None = None, workers: int = 2, progress: bool = True,
        summarise_only: bool = False) -> dict:
    """Run every task not done yet (``summarise_only``: none) and write the summary of what is done."""
    from rankorder.cluster import client as cluster_client

    out = io.check_out_dir(out)
    todo = plan(s, meshes.build(s.objects))
    records = {t["dir"]: tasks.done(out, t) for t in todo}
    pending = [] if summarise_only else [t for t in todo if records[t["dir"]] is None]
    if pending and scheduler is None:
        budget.check(f"--workers {workers}: {workers} local Monty worker processes at about "
                     f"{budget.human(budget.MONTY_WORKER_BYTES)} each", workers * budget.MONTY_WORKER_BYTES)
    client, cluster = cluster_client(scheduler, workers, processes=True) if pending else (None, None)
    out.mkdir(parents=True, exist_ok=True)
    bar = _bar(sum(_episodes(t) for t in todo), sum(_episodes(t) for t in todo if records[t["dir"]] is not None),
               progress)
    if pending:
        from distributed import as_completed

        futures = {}
        try:
            trained = {}
            for t in pending:
                after = trained.get(t.get("model", "").split("/")[0])
                f = client.submit(tasks.execute, t, str(out.resolve()), *([after] if after is not None else []),
                                  key=f"rankorder-monty-{t['dir'].replace('/', '-')}", priority=t["priority"],
                                  pure=False)
                futures[f.key] = (f, t)
                if t["kind"] == "train":
                    trained[t["dir"]] = f
            for f in as_completed([f for f, _ in futures.values()]):
                task = futures[f.key][1]
                if f.status == "error":
                    raise RankorderError(f"Monty task {task['dir']} failed: {f.exception()} (its log: "
                                         f"{out / task['dir'] / 'monty.log'}); rerun to resume")
                records[task["dir"]] = f.result()
                bar.update(_episodes(task))
        except BaseException:
            client.cancel([f for f, _ in futures.values()])  # finished tasks keep their files
            raise
        finally:
            bar.close()
            client.close()
            if cluster is not None:
                cluster.close()
    bar.close()
    result = summary.summarise({**asdict(s), "noise_standard": STANDARD_NOISE}, todo, records)
    if (out / "train-packet" / "pretrained" / "model.pt").is_file():
        result["packet_model"] = diagnostics.packet_model(out / "train-packet" / "pretrained" / "model.pt")
    io.write_json(out / "protocol.json", result)
    io.write_text(out / "table.md", summary.table(result))
    io.atomic_write(out / "monty.png", lambda p: summary.figure(result, p))
    return result


def _episodes(task: dict) -> int:
    return len(task["objects"]) * len(task["rotations"])


def _bar(total: int, done: int, enabled: bool):
    import os

    from tqdm import tqdm

    stream = os.fdopen(os.dup(2), "w", buffering=1)
    return tqdm(total=total, initial=done, unit="episode", file=stream, disable=not enabled, dynamic_ncols=True)
