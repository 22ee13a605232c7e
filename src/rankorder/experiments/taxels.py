"""A taxel array on the fingertip pad: each taxel's pressure from the surface's penetration of the pad.

The pad is a square of ``rows x cols`` taxels at ``pitch`` world units,
centred on the contact point ``p0`` and lying in the contact's tangent plane
(a compliant fingertip conforms to the surface it presses); its in-plane axes
are the world x axis projected on that plane and the normal's cross product
with it (the hand does not turn with the sweep direction). The finger is
pressed ``indentation`` past the first touch, along ``-n0``.

Pressure, in three steps (a Winkler elastic foundation under an elastomer skin):

1. *Penetration.* ``samples x samples`` rays along ``-n0`` cover the pad; at
   each sample the surface's height above the tangent plane is
   ``h = (q - p0) . n0`` and the penetration ``max(indentation + h, 0)``. A
   ray that misses (the surface falls away past the pad's width) is no
   contact: penetration 0.
2. *Spatial kernel.* The skin spreads load: taxel ``j`` reads the mean of
   the penetrations weighted by ``exp(-|x_s - x_j|^2 / (2 kernel^2))`` over
   the samples ``s`` of the pad.
3. *Transduction.* ``1 - exp(-P_j / indentation)`` (saturating: a flat full
   contact reads ``1 - e^-1 = 0.63``), plus read noise ``N(0, noise)``,
   clipped to [0, 1].

A flat face loads every taxel alike (only read noise orders them); a dome
loads the centre most; an edge or a silhouette leaves taxels unloaded.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from rankorder import validation as check


@dataclass(frozen=True)
class TaxelPad:
    """The pad's geometry and skin (world units; the meshes are 10 units across)."""

    rows: int = 4
    cols: int = 4
    pitch: float = 0.4        # between taxel centres: a 1.6 x 1.6 pad
    indentation: float = 0.1  # pressed past the first touch, along -n0
    kernel: float = 0.2       # s.d. of the skin's spatial kernel
    samples: int = 8          # penetration rays per side of the pad
    noise: float = 0.01       # read noise, s.d. in pressure units

    def __post_init__(self) -> None:
        for name in ("rows", "cols", "samples"):
            check.count(getattr(self, name), name)
        for name in ("pitch", "indentation", "kernel"):
            check.positive(getattr(self, name), name)
        check.in_range(self.noise, "noise", 0.0, np.inf, hi_open=True)

    @property
    def size(self) -> tuple[float, float]:
        """The pad's extent along its two axes: one pitch per taxel."""
        return self.cols * self.pitch, self.rows * self.pitch

    def taxel_positions(self) -> np.ndarray:
        """(rows * cols, 2) taxel centres in pad coordinates, row by row."""
        u = (np.arange(self.cols) - (self.cols - 1) / 2) * self.pitch
        v = (np.arange(self.rows) - (self.rows - 1) / 2) * self.pitch
        return np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)

    def sample_positions(self) -> np.ndarray:
        """(samples^2, 2) penetration samples: cell centres of a samples x samples grid over the pad."""
        w, h = self.size
        u = (np.arange(self.samples) + 0.5) / self.samples * w - w / 2
        v = (np.arange(self.samples) + 0.5) / self.samples * h - h / 2
        return np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)

    def kernel_weights(self) -> np.ndarray:
        """(taxels, samples^2) row-normalised weights of the skin's Gaussian kernel."""
        d2 = ((self.taxel_positions()[:, None] - self.sample_positions()[None]) ** 2).sum(-1)
        w = np.exp(-d2 / (2 * self.kernel ** 2))
        return w / w.sum(axis=1, keepdims=True)


def pad_axes(n0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit in-plane axes (..., 3) of a pad with normal ``n0``: world x projected on the plane (y if n0 ~ x)."""
    n = n0 / np.maximum(np.linalg.norm(n0, axis=-1, keepdims=True), 1e-12)
    ref = np.where(np.abs(n[..., :1]) > 0.9, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    e1 = ref - (ref * n).sum(-1, keepdims=True) * n
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    return e1, np.cross(n, e1)


#: ``cast(starts, ends)`` (m, 3) each -> (hit mask (m,), hit points (m, 3)): the scene's ray test
Caster = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def penetration(cast: Caster, p0: np.ndarray, n0: np.ndarray, pad: TaxelPad) -> np.ndarray:
    """(..., samples^2) penetration of the surface into the pad at every sample, world units."""
    n = n0 / np.maximum(np.linalg.norm(n0, axis=-1, keepdims=True), 1e-12)
    e1, e2 = pad_axes(n)
    s = pad.sample_positions()
    reach = max(pad.size)  # rays from a pad width above the tangent plane to a pad width below it
    on_plane = p0[..., None, :] + s[:, 0, None] * e1[..., None, :] + s[:, 1, None] * e2[..., None, :]
    starts = on_plane + reach * n[..., None, :]
    ends = on_plane - reach * n[..., None, :]
    hit, pts = cast(starts.reshape(-1, 3), ends.reshape(-1, 3))
    hit = hit.reshape(on_plane.shape[:-1])
    h = ((pts.reshape(on_plane.shape) - p0[..., None, :]) * n[..., None, :]).sum(-1)
    return np.where(hit, np.maximum(pad.indentation + h, 0.0), 0.0)


def pressures(cast: Caster, p0: np.ndarray, n0: np.ndarray, pad: TaxelPad,
              rng: np.random.Generator) -> np.ndarray:
    """(..., rows * cols) taxel readings in [0, 1] at contacts ``p0`` with normals ``n0`` (..., 3)."""
    load = penetration(cast, p0, n0, pad) @ pad.kernel_weights().T
    reading = 1.0 - np.exp(-load / pad.indentation)
    return np.clip(reading + pad.noise * rng.standard_normal(reading.shape), 0.0, 1.0)
