"""CPU of each rankorder arm against stock's, measured side by side on the same episodes.

The protocol's cost table (docs/monty.md) divides each arm's CPU by its Monty
steps over chunks that ran hours apart. On this machine the CPU a Monty step
costs moves by up to 2x over hours with the same code and the same episodes
(MuJoCo's software rendering is most of a step), so that table mixes the arms'
cost with the machine's. Here each arm and stock run at the same time, as two
processes, on the same ``--objects`` episodes of the protocol's seed-0 chunk
(rotation 0, standard noise), with the protocol's trained models; each
process's CPU in its episodes (the experiment's set-up left out) is divided by
its Monty steps. Both runs must give the
protocol's own episodes for those objects (``same_as_protocol``).

Run it in the Monty environment, after the protocol's trainings:

    .venv-monty/bin/python benchmarks/monty_cost.py                  # every arm, 5 episodes each (~15 min)
    .venv-monty/bin/python benchmarks/monty_cost.py --arms packet --objects 3

Output: benchmarks/results/monty_cost.json (``--out``): per arm, both runs' CPU,
Monty steps and CPU ms per step, the per-step ratio, and the per-episode
ratio that follows from it and the protocol's steps per episode.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
PROTOCOL = ROOT / "benchmarks" / "results" / "monty"
CHUNK = "eval/{arm}/noise0.002/seed0/rot0"
KEYS = ("object", "result", "matching_steps", "monty_steps", "rotation_error_deg")


def now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def parser(description: str, arms: str, objects: int, out: str, objects_help: str) -> argparse.ArgumentParser:
    """The options every benchmarks/monty_*.py script shares: ``--arms``, ``--objects``, ``--protocol``, ``--out``."""
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--arms", default=arms)
    ap.add_argument("--objects", type=int, default=objects, help=objects_help)
    ap.add_argument("--protocol", type=Path, default=PROTOCOL, help="the protocol's OUT (trained models, chunks)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / out)
    return ap


def parse(ap: argparse.ArgumentParser, argv) -> argparse.Namespace:
    args = ap.parse_args(argv)
    if not 1 <= args.objects <= 10:
        ap.error(f"--objects must be 1-10 (a chunk has 10 episodes), got {args.objects}")
    return args


def as_the_workers() -> None:
    """This process's threads and GL as the protocol's workers have them."""
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    os.environ.setdefault("MUJOCO_GL", "egl")


def record(script: str, **fields) -> dict:
    """A result's head: the command that made it (as run from the repository), ``fields``, its start."""
    return {"command": " ".join([".venv-monty/bin/python", f"benchmarks/{script}", *sys.argv[1:]]), **fields,
            "started": now(), "arms": {}}


def write(result: dict, out: Path) -> int:
    from rankorder import io

    result["finished"] = now()
    io.write_json(out, result)
    print(f"wrote {out}")
    return 0


def protocol_episodes(protocol: Path, arm: str, objects: int) -> list[dict]:
    """The protocol's own record of the chunk's first ``objects`` episodes of ``arm``, as a run here returns them."""
    return [{k: e[k] for k in KEYS} for e in chunk(protocol, arm)["episodes"][:objects]]


def chunk(protocol: Path, arm: str) -> dict:
    f = protocol / CHUNK.format(arm=arm) / "done.json"
    if not f.is_file():
        raise SystemExit(f"monty_cost: {f} is missing: run the protocol's seed-0 chunk of {arm!r} first")
    return json.loads(f.read_text())


def child(protocol: Path, arm: str, objects: int, out: Path) -> dict:
    """One arm's run of the chunk's first ``objects`` episodes in this process (``tasks.execute``)."""
    from rankorder.monty import experiments, tasks

    episode_cpu = []
    run_episode = experiments._Ticks.run_episode

    def timed(self):  # the episodes alone, without the experiment's set-up
        t0 = time.process_time()
        run_episode(self)
        episode_cpu.append(time.process_time() - t0)

    experiments._Ticks.run_episode = timed
    task = chunk(protocol, arm)["task"]
    task = dict(task, objects=task["objects"][:objects], dir="eval/cost")
    model = task["model"].split("/")[0]
    (out / model).symlink_to(protocol / model)
    record = tasks.execute(task, str(out))
    return {"cpu_s": record["cpu_s"], "episodes_cpu_s": sum(episode_cpu), "wall_s": record["wall_s"],
            "episodes": [{k: e[k] for k in KEYS} for e in record["episodes"]]}


def side_by_side(protocol: Path, arm: str, objects: int) -> dict:
    """``arm`` and stock, each in its own process, started together."""
    with tempfile.TemporaryDirectory(prefix="monty-cost-") as tmp:
        procs = {}
        for a in (arm, "stock"):
            (Path(tmp) / a).mkdir()
            procs[a] = subprocess.Popen([sys.executable, __file__, "--child", a, "--objects", str(objects),
                                         "--protocol", str(protocol), "--scratch", str(Path(tmp) / a)],
                                        stdout=subprocess.PIPE, text=True)
        runs = {}
        for a, p in procs.items():
            stdout, _ = p.communicate()
            if p.returncode != 0:
                raise SystemExit(f"monty_cost: the {a!r} run failed (exit {p.returncode})")
            runs[a] = json.loads(stdout.strip().splitlines()[-1])
    out = {}
    for a, r in runs.items():
        steps = sum(e["monty_steps"] for e in r["episodes"])
        out[a] = {**r, "monty_steps": steps, "cpu_ms_per_monty_step": 1000 * r["episodes_cpu_s"] / steps,
                  "same_as_protocol": r["episodes"] == protocol_episodes(protocol, a, objects)}
    return out


def main(argv=None) -> int:
    ap = parser(__doc__, "packet,packet-stdp,packet-stdp-lambda,latency,all", 5, "monty_cost.json",
                "episodes per run: the chunk's first N objects")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--scratch", type=Path, help=argparse.SUPPRESS)
    args = parse(ap, argv)
    as_the_workers()
    if args.child:
        print(json.dumps(child(args.protocol, args.child, args.objects, args.scratch)))
        return 0
    summary = json.loads((args.protocol / "protocol.json").read_text())["arms"]
    result = record("monty_cost.py", objects=args.objects, chunk=CHUNK)
    for arm in args.arms.split(","):
        runs = side_by_side(args.protocol, arm, args.objects)
        per_step = runs[arm]["cpu_ms_per_monty_step"] / runs["stock"]["cpu_ms_per_monty_step"]
        steps = summary[arm]["monty_steps"] / summary["stock"]["monty_steps"]
        result["arms"][arm] = {"runs": runs, "per_step_vs_stock": per_step,
                               "protocol_steps_per_episode_vs_stock": steps,
                               "per_episode_vs_stock": per_step * steps}
        print(f"{arm}: {per_step:.2f}x stock per Monty step, {steps:.2f}x its steps per episode, "
              f"{per_step * steps:.2f}x per episode", flush=True)
    return write(result, args.out)

if __name__ == "__main__":
    sys.exit(main())
