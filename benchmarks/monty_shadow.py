"""Where a Monty step's rendering CPU goes: the directional light's shadow map, timed inside real protocol episodes.

tbp.monty's MuJoCo scene has one directional light, which casts shadows at
MuJoCo's default shadow-map size (``visual.quality.shadowsize``, 4096). Every
colour image then draws the 4096 x 4096 shadow map first, which on software
rendering (Mesa llvmpipe, ``MUJOCO_GL=egl`` without a GPU) is most of a render.
This script runs the first ``--objects`` episodes of one protocol chunk, as
the protocol's workers run them, and times each of Monty's renders by kind
(colour, depth). Every ``--every``-th colour render is also rendered a second
time with the light's shadow switched off, on the same scene and camera, timed
and compared pixel by pixel with Monty's; that image is then discarded, so
Monty sees only its own renders, and the episodes must be the protocol's own
(``same_as_protocol``).

    .venv-monty/bin/python benchmarks/monty_shadow.py              # stock and packet, 2 episodes each (~3 min)
    .venv-monty/bin/python benchmarks/monty_shadow.py --arms latency --objects 3

Output: benchmarks/results/monty_shadow.json (``--out``).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from monty_cost import as_the_workers, child, parse, parser, protocol_episodes, record, write  # noqa: E402

KINDS = ("colour", "depth", "colour_without_shadow")


def fresh() -> dict:
    return {**{k: [0, 0.0] for k in KINDS}, "shadow_size": set(), "lights_casting_shadows": set(),
            "pixels_the_shadow_changes": []}


def timed_renders(every: int) -> dict:
    """Wrap ``mujoco.Renderer.render`` to time every call by kind; returns the running totals (clear them to reset)."""
    import mujoco

    totals = fresh()
    render = mujoco.Renderer.render

    def wrapped(self, *a, **kw):
        kind = "depth" if self._depth_rendering else "other" if self._segmentation_rendering else "colour"
        t0 = time.process_time()
        out = render(self, *a, **kw)
        if kind in totals:
            totals[kind][0] += 1
            totals[kind][1] += time.process_time() - t0
        if kind == "colour":
            totals["shadow_size"].add(int(self.model.vis.quality.shadowsize))
            totals["lights_casting_shadows"].add(sum(self.scene.lights[i].castshadow for i in range(self.scene.nlight)))
            if totals["colour"][0] % every == 0:
                lights = [self.scene.lights[i] for i in range(self.scene.nlight)]
                cast = [light.castshadow for light in lights]
                for light in lights:
                    light.castshadow = 0
                try:
                    t0 = time.process_time()
                    plain = render(self)
                    totals["colour_without_shadow"][0] += 1
                    totals["colour_without_shadow"][1] += time.process_time() - t0
                finally:
                    for light, c in zip(lights, cast):
                        light.castshadow = c
                changed = int((plain != out).any(axis=-1).sum())
                totals["pixels_the_shadow_changes"].append(changed)
        return out

    mujoco.Renderer.render = wrapped
    return totals


def measure(protocol: Path, arm: str, objects: int, totals: dict) -> dict:
    """``arm``'s first ``objects`` episodes of the chunk, with every render timed."""
    totals.update(fresh())
    with tempfile.TemporaryDirectory(prefix="monty-shadow-") as tmp:
        r = child(protocol, arm, objects, Path(tmp))
    steps = sum(e["monty_steps"] for e in r["episodes"])
    changed = totals["pixels_the_shadow_changes"]
    return {
        "episodes": r["episodes"], "same_as_protocol": r["episodes"] == protocol_episodes(protocol, arm, objects), "monty_steps": steps,
        "episodes_cpu_s": r["episodes_cpu_s"], "cpu_ms_per_monty_step": 1000 * r["episodes_cpu_s"] / steps,
        "shadow_size": sorted(totals["shadow_size"]), "lights_casting_shadows": sorted(totals["lights_casting_shadows"]),
        "renders": {k: {"count": totals[k][0], "cpu_ms_each": 1000 * totals[k][1] / totals[k][0] if totals[k][0]
                        else None} for k in KINDS},
        "pixels_the_shadow_changes": {"renders_compared": len(changed),
                                      "renders_with_a_changed_pixel": sum(n > 0 for n in changed),
                                      "changed_pixels_mean": sum(changed) / len(changed) if changed else None,
                                      "changed_pixels_max": max(changed, default=None)},
        "colour_renders_share_of_episode_cpu": totals["colour"][1] / r["episodes_cpu_s"],
        "renders_share_of_episode_cpu": (totals["colour"][1] + totals["depth"][1]) / r["episodes_cpu_s"],
    }


def main(argv=None) -> int:
    ap = parser(__doc__, "stock,packet", 2, "monty_shadow.json", "episodes per arm: the chunk's first N objects")
    ap.add_argument("--every", type=int, default=10, help="render every N-th colour image without the shadow too")
    args = parse(ap, argv)
    if args.every < 1:
        ap.error(f"--every must be >= 1, got {args.every}")
    as_the_workers()
    from rankorder.monty import run  # noqa: F401  (the workers' LP_NUM_THREADS)

    totals = timed_renders(args.every)
    result = record("monty_shadow.py", objects=args.objects)
    for arm in args.arms.split(","):
        a = result["arms"][arm] = measure(args.protocol, arm, args.objects, totals)
        ms = {k: v["cpu_ms_each"] for k, v in a["renders"].items()}
        px = a["pixels_the_shadow_changes"]
        print(f"{arm}: {a['cpu_ms_per_monty_step']:.1f} ms per Monty step; colour render {ms['colour']:.2f} ms "
              f"({ms['colour_without_shadow']:.2f} without the shadow), depth {ms['depth']:.2f} ms; renders "
              f"{100 * a['renders_share_of_episode_cpu']:.0f} % of the CPU; the shadow changed "
              f"{px['renders_with_a_changed_pixel']} of {px['renders_compared']} colour images compared; "
              f"same as the protocol: {a['same_as_protocol']}", flush=True)
    return write(result, args.out)

if __name__ == "__main__":
    sys.exit(main())
