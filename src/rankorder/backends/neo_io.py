"""A Result as neo objects: one Segment per trial, one SpikeTrain per neuron; NIX files via nixio."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rankorder import io


def result_to_block(result):
    import neo
    import quantities as pq

    dt = result.network.dt
    block = neo.Block(name=result.network.name, backend=result.backend, steps=result.steps, dt_s=dt,
                      trials=result.trials)
    for b in range(result.trials):
        seg = neo.Segment(name=f"trial {b}", trial=b)
        for pop, s in result.spikes.items():
            mine = s[s[:, 0] == b]
            for i in range(result.network.size(pop)):
                times = mine[mine[:, 2] == i, 1] * dt
                st = neo.SpikeTrain(times * pq.s, t_start=0 * pq.s, t_stop=result.steps * dt * pq.s,
                                    name=f"{pop}[{i}]", population=pop, neuron=i)
                seg.spiketrains.append(st)
        block.segments.append(seg)
    return block


def write_nix(result, path) -> Path:
    from neo.io import NixIO

    def write(tmp: Path) -> None:
        tmp.unlink(missing_ok=True)
        with NixIO(str(tmp), mode="ow") as f:
            f.write_block(result_to_block(result))

    return io.atomic_write(Path(path), write)


def read_spikes(path) -> dict[str, np.ndarray]:
    """Spikes from a NIX file written by :func:`write_nix`: {population: (n, 3) (trial, step, neuron)}."""
    from neo.io import NixIO

    with NixIO(str(path), mode="ro") as f:
        block = f.read_block()
    dt = float(block.annotations["dt_s"])
    out: dict[str, list] = {}
    for seg in block.segments:
        b = int(seg.annotations["trial"])
        for st in seg.spiketrains:
            rows = out.setdefault(st.annotations["population"], [])
            steps = np.rint(st.rescale("s").magnitude / dt).astype(np.int64)
            rows.extend((b, int(k), int(st.annotations["neuron"])) for k in steps)
    return {pop: np.array(sorted(r), dtype=np.int64).reshape(-1, 3) for pop, r in out.items()}
