"""``python -m rankorder.monty``: what ``rankorder monty ...`` runs in the Monty environment."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from pathlib import Path

from rankorder.errors import RankorderError, Terminated


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2, as the main CLI
        print(f"rankorder: error: {self.prog}: {message}", file=sys.stderr)
        sys.exit(2)


def _stop(exc: type[BaseException]):
    """The first Ctrl-C or SIGTERM stops the run; the signals after it are ignored, so they do not cut off the
    cleanup it started (closing Dask's cluster). A terminal's Ctrl-C and a process group's SIGTERM reach this
    interpreter twice: once directly, once passed on by ``rankorder monty``. SIGKILL still stops it at once."""
    def handler(signum, frame):
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
        raise exc
    return handler


def main(argv: list[str] | None = None) -> int:
    """Exit codes as the main CLI's: 0 done, 2 a user's mistake, 130 interrupted, 143 terminated (finished tasks
    keep their files, the Dask tasks still queued are cancelled)."""
    signal.signal(signal.SIGTERM, _stop(Terminated))
    signal.signal(signal.SIGINT, _stop(KeyboardInterrupt))
    try:
        return _main(argv)
    except Terminated:
        print("rankorder: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("rankorder: interrupted", file=sys.stderr)
        return 130


def _main(argv: list[str] | None) -> int:
    # one thread per process: the machine is shared, and seeds may run as parallel processes
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    os.environ.setdefault("MUJOCO_GL", "egl")
    p = _Parser(prog="rankorder monty")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    b = sub.add_parser("benchmark")
    b.add_argument("--protocol", default="10distinctobj")
    b.add_argument("--objects", default=None, help="comma-separated; default: the protocol's ten objects")
    b.add_argument("--arms", default="stock,packet,packet-stdp,packet-stdp-lambda,latency,all")
    b.add_argument("--seeds", type=int, default=3)
    b.add_argument("--rotations", type=int, default=None, help="training rotations: the first N of Monty's 14")
    b.add_argument("--eval-rotations", type=int, default=None, help="random evaluation rotations per seed")
    b.add_argument("--quick", action="store_true")
    b.add_argument("--exploration-steps", type=int, default=None)
    b.add_argument("--max-eval-steps", type=int, default=None)
    b.add_argument("--noise-levels", default=None, help="location noise levels in m, Monty's 0.002 first")
    b.add_argument("--scheduler", default=None, help="an existing Dask scheduler, tcp://HOST:PORT")
    b.add_argument("--workers", type=int, default=2, help="local Dask worker processes")
    b.add_argument("--summarise-only", action="store_true", help="run nothing: summarise the tasks already done")
    b.add_argument("--json", action="store_true")
    b.add_argument("--progress", action=argparse.BooleanOptionalAction, default=True)
    b.add_argument("--out", type=Path, default=Path("results/monty"))
    m = sub.add_parser("meshes")
    m.add_argument("--objects", default="mug,duck,bunny,torus,lego")
    args = p.parse_args(argv)
    try:
        objects = [o.strip() for o in (args.objects or "").split(",") if o.strip()]
        if args.command == "meshes":
            from rankorder.monty import meshes

            print(meshes.build(objects))
            return 0
        from rankorder.monty import benchmark, summary

        def floats(text):
            try:
                return [float(x) for x in text.split(",") if x.strip()]
            except ValueError:
                raise RankorderError(f"--noise-levels must be numbers separated by commas, got {text!r}") from None

        spec = benchmark.spec(args.protocol, [a.strip() for a in args.arms.split(",") if a.strip()], args.seeds,
                              quick=args.quick, objects=objects if args.objects else None, rotations=args.rotations,
                              eval_rotations=args.eval_rotations, exploration_steps=args.exploration_steps,
                              max_eval_steps=args.max_eval_steps,
                              noise_levels=floats(args.noise_levels) if args.noise_levels else None)
        if args.workers < 1:
            raise RankorderError(f"--workers must be >= 1, got {args.workers}")
        result = benchmark.run(spec, args.out, scheduler=args.scheduler, workers=args.workers, progress=args.progress,
                               summarise_only=args.summarise_only)
    except RankorderError as e:
        print(f"rankorder: error: {e}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(summary.table(result), end="")
        print(f"wrote {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
