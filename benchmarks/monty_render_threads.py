"""CPU of Monty's episodes with MuJoCo's software rendering in the worker's own thread, against Mesa's default.

Two thirds of a Monty step's CPU on this machine is Mesa's llvmpipe, which by
default starts a rasterizer thread per CPU in every process. The benchmark runs
a worker process per core, so those threads only contend. ``rankorder.monty.run``
therefore sets ``LP_NUM_THREADS=0`` (render in the calling thread) unless it is
set. Here the same episodes of one protocol chunk run in two processes at the
same time, one with ``LP_NUM_THREADS=0`` and one with Mesa's default
(``LP_NUM_THREADS`` = the number of CPUs), and each process's CPU in its
episodes is compared. Both must give the protocol's own episodes
(``same_as_protocol``): the threads change the cost, not the pixels.

    .venv-monty/bin/python benchmarks/monty_render_threads.py                 # packet and stock, 3 episodes each
    .venv-monty/bin/python benchmarks/monty_render_threads.py --arms latency --objects 5

Output: benchmarks/results/monty_render_threads.json (``--out``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from monty_cost import parse, parser, protocol_episodes, record, write  # noqa: E402

SETTINGS = {"own thread": "0", "Mesa's default": str(os.cpu_count())}


def side_by_side(protocol: Path, arm: str, objects: int) -> dict:
    runs = {}
    with tempfile.TemporaryDirectory(prefix="monty-render-") as tmp:
        procs = {}
        for name, threads in SETTINGS.items():
            scratch = Path(tmp) / threads
            scratch.mkdir()
            procs[name] = subprocess.Popen(
                [sys.executable, str(Path(__file__).with_name("monty_cost.py")), "--child", arm, "--objects",
                 str(objects), "--protocol", str(protocol), "--scratch", str(scratch)],
                stdout=subprocess.PIPE, text=True, env={**os.environ, "LP_NUM_THREADS": threads})
        for name, p in procs.items():
            stdout, _ = p.communicate()
            if p.returncode != 0:
                raise SystemExit(f"monty_render_threads: the {name!r} run of {arm!r} failed (exit {p.returncode})")
            runs[name] = json.loads(stdout.strip().splitlines()[-1])
    expected = protocol_episodes(protocol, arm, objects)
    for name, r in runs.items():
        r.update(lp_num_threads=SETTINGS[name], same_as_protocol=r["episodes"] == expected)
    return {"runs": runs,
            "own_thread_vs_default": runs["own thread"]["episodes_cpu_s"] / runs["Mesa's default"]["episodes_cpu_s"]}


def main(argv=None) -> int:
    args = parse(parser(__doc__, "packet,stock", 3, "monty_render_threads.json",
                        "episodes per run: the chunk's first N objects"), argv)
    result = record("monty_render_threads.py", cpus=os.cpu_count(), objects=args.objects)
    for arm in args.arms.split(","):
        result["arms"][arm] = side_by_side(args.protocol, arm, args.objects)
        print(f"{arm}: own thread {result['arms'][arm]['own_thread_vs_default']:.3f}x Mesa's default CPU", flush=True)
    return write(result, args.out)

if __name__ == "__main__":
    sys.exit(main())
