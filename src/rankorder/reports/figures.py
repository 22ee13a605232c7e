"""Report figures (matplotlib, PNG): spike raster, learned weights, energy per inference."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rankorder import io
from rankorder.errors import RankorderError
from rankorder.traversal import params_of, plastic


def pyplot():
    """matplotlib's pyplot on the non-interactive Agg backend (imported only when a figure is drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


_plt = pyplot


def _save(fig, path: Path) -> None:
    plt = _plt()
    fig.tight_layout()
    io.atomic_write(Path(path), lambda p: fig.savefig(p, format="png", dpi=100))
    plt.close(fig)


def _traversal_params(network):
    try:
        return params_of(network)
    except RankorderError:
        return None


def raster(path: Path, network, spikes: dict[str, np.ndarray], steps: int, trial: int, title: str = "") -> Path:
    """One trial's spikes, every population and input, with the contact onsets and spike packets marked."""
    plt = _plt()
    order = [i.name for i in network.inputs] + [p.name for p in network.populations]
    fig, ax = plt.subplots(figsize=(10, 5.5))
    base, ticks, labels = 0.0, [], []
    for k, name in enumerate(order):
        n = network.size(name)
        h = max(float(n), 12.0)  # small populations get room to be read
        s = spikes[name]
        s = s[s[:, 0] == trial]
        ax.scatter(s[:, 1], base + (s[:, 2] + 0.5) * h / n, s=4 if n > 12 else 14, marker="." if n > 12 else "|",
                   color=f"C{k % 10}", linewidths=1)
        ticks.append(base + h / 2)
        labels.append(f"{name} ({n})")
        base += h
        ax.axhline(base, color="0.8", lw=0.5)
    p = _traversal_params(network)
    if p is not None and "contacts" in spikes:
        c = spikes["contacts"]
        c = c[c[:, 0] == trial]
        T = p.period_steps
        for t in range(p.contacts):
            ax.axvline(t * T, color="k", ls="--", lw=0.8)
            ax.text(t * T + 1, base + 0.5, f"contact {t}", fontsize=7, va="bottom")
            inside = c[(c[:, 1] >= t * T) & (c[:, 1] < (t + 1) * T), 1]
            if inside.size:
                ax.axvspan(inside.min() - 0.5, inside.max() + 0.5, color="gold", alpha=0.25, lw=0,
                           label="spike packet" if t == 0 else None)
        ax.axvline(p.contacts * T, color="grey", ls=":", lw=0.8)
        ax.text(p.contacts * T + 1, base + 0.5, "readout ramp", fontsize=7, va="bottom", color="grey")
        ax.legend(loc="upper right", fontsize=7)
    ax.set_yticks(ticks, labels, fontsize=7)
    ax.set_xlim(-1, steps)
    ax.set_ylim(0, base + 6)
    ax.set_xlabel(f"step (dt = {network.dt * 1000:g} ms)")
    ax.set_title(title or f"Spike raster, trial {trial}")
    _save(fig, path)
    return Path(path)


def weights(path: Path, network) -> Path:
    """Learned weights per class: previous-packet feature i (row) onto feature j's detectors (column)."""
    plt = _plt()
    p = _traversal_params(network)
    if p is not None:
        mats = [(f"class {c}", network.projection(plastic(c)).weights[:, :: p.levels]) for c in range(p.n_classes)]
        xlabel, ylabel = "post feature j", "pre feature i (previous contact)"
    else:
        mats = [(pr.name, pr.weights) for pr in network.plastic_projections]
        xlabel, ylabel = "post neuron", "pre neuron"
    if not mats:
        raise RankorderError(f"network {network.name!r} has no plastic projection: no weights to draw")
    lim = max(float(np.abs(m).max()) for _, m in mats) or 1.0
    fig, axes = plt.subplots(1, len(mats), figsize=(3.2 * len(mats) + 1, 3.2), squeeze=False)
    for ax, (name, m) in zip(axes[0], mats):
        im = ax.imshow(m, cmap="viridis", vmin=0, vmax=lim, aspect="auto" if max(m.shape) > 12 else "equal")
        if max(m.shape) <= 6:
            for (i, j), v in np.ndenumerate(m):
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=8, color="w" if v < lim / 2 else "k")
        if max(m.shape) <= 12:
            ax.set_xticks(range(m.shape[1]))
            ax.set_yticks(range(m.shape[0]))
        ax.set_title(name)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel(ylabel, fontsize=8)
    fig.colorbar(im, ax=axes[0, -1], shrink=0.8)
    fig.suptitle("Learned weights", fontsize=10)
    _save(fig, path)
    return Path(path)


def energy(path: Path, series: dict[str, list[dict]]) -> Path:
    """Energy per inference (pJ, log scale) per profile; ``series``: {label: energy rows}, one bar group each."""
    plt = _plt()
    profiles = []
    for rows in series.values():
        for r in rows:
            if r["profile"] not in profiles:
                profiles.append(r["profile"])
    bars = []
    for label, rows in series.items():
        by = {r["profile"]: r for r in rows}
        bars.append((f"{label}: spiking network", [by[p]["network"]["pj"] if p in by and by[p]["network"]["priced"]
                                                   else np.nan for p in profiles]))
    first = next(iter(series.values()))
    by = {r["profile"]: r for r in first}
    if any("dense" in r for r in first):
        bars.append(("dense baseline", [by[p]["dense"]["pj"] if p in by and "dense" in by[p] and by[p]["dense"]["priced"]
                                        else np.nan for p in profiles]))
    fig, ax = plt.subplots(figsize=(7, 3.8))
    x = np.arange(len(profiles))
    w = 0.8 / max(len(bars), 1)
    for k, (label, vals) in enumerate(bars):
        v = np.asarray(vals, dtype=float)
        ax.bar(x + (k - (len(bars) - 1) / 2) * w, np.where(np.isnan(v), 0, v), w, label=label, color=f"C{k}")
    ax.set_yscale("log")
    ax.set_xticks(x, profiles)
    ax.set_ylabel("energy per inference (pJ, proxy)")
    ax.set_title("Energy proxy per inference (counts x published per-op energies)")
    ax.legend(fontsize=7)
    _save(fig, path)
    return Path(path)


def raster_diff(path: Path, network, a: dict[str, np.ndarray], b: dict[str, np.ndarray], steps: int, trial: int,
                title: str = "") -> Path:
    """One trial of two runs of the same network: spikes in both (grey), only in A (red), only in B (blue)."""
    plt = _plt()
    order = [i.name for i in network.inputs] + [p.name for p in network.populations]
    fig, ax = plt.subplots(figsize=(10, 5.5))
    base, ticks, labels = 0.0, [], []
    for name in order:
        n = network.size(name)
        h = max(float(n), 12.0)
        ta, tb = (np.asarray(r.get(name, np.zeros((0, 3), int))).reshape(-1, 3) for r in (a, b))
        sa = set(map(tuple, ta[ta[:, 0] == trial].tolist()))
        sb = set(map(tuple, tb[tb[:, 0] == trial].tolist()))
        for group, color, label in ((sa & sb, "0.6", "both"), (sa - sb, "C3", "only A"), (sb - sa, "C0", "only B")):
            if group:
                g = np.array(sorted(group))
                ax.scatter(g[:, 1], base + (g[:, 2] + 0.5) * h / n, s=12, marker="|",
                           color=color, label=label if label not in ax.get_legend_handles_labels()[1] else None)
        ticks.append(base + h / 2)
        labels.append(f"{name} ({n})")
        base += h
        ax.axhline(base, color="0.8", lw=0.5)
    ax.set_yticks(ticks, labels, fontsize=7)
    ax.set_xlim(-1, steps)
    ax.set_ylim(0, base + 6)
    ax.set_xlabel(f"step (dt = {network.dt * 1000:g} ms)")
    ax.set_title(title or f"Trial {trial}: A vs B")
    if ax.get_legend_handles_labels()[1]:
        ax.legend(loc="upper right", fontsize=7)
    _save(fig, path)
    return Path(path)
