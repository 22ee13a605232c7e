"""A tactile benchmark on real meshes: a simulated fingertip sweeps pybullet_data objects.

pybullet runs in DIRECT mode (no GUI); nothing is cached on disk. Every mesh
is rotated to z-up, centred on its bounding box and scaled so its largest
extent is ``SIZE`` world units. The fingertip presses down (-z) and moves in
a straight line across the object in the x-y plane; every ``spacing`` world
units of commanded travel it takes a reading, and a reading whose centre ray
hits the surface is a *contact*. At each contact ``rayTestBatch`` also casts
``RING`` neighbouring rays on a circle of radius ``probe`` around it; the
five surface features come from how those neighbours sit against the
contact's tangent plane (docs/tasks.md):

``flatness``  ``exp(-rms(d) / s)``
``convexity`` ``tanh(max(-mean(d), 0) / s)``
``concavity`` ``tanh(max(mean(d), 0) / s)``
``edge``      ``tanh(std(d) / s)``
``slope``     ``1 - |n_z|``

with ``d_i = ((p_i - p_0) . n_0) / probe`` (clipped to [-1, 1]), ``s = 0.15``.

Misses: a reading whose centre ray misses is no contact (the finger is off
the object; its travel still counts towards the next onset). A neighbour
ray that misses counts as ``d_i = -1`` (the surface drops away by at least
a probe radius: a silhouette edge). A sweep with fewer than ``k`` contacts is
redrawn with a fresh direction and offset; an object that cannot give ``k``
contacts in 50 draws per sweep raises an error naming it.

What the finger reads is ``Sensor.kind``: ``ring`` (the default, above) or
``taxels``, a 4 x 4 pressure array on the fingertip pad from the same
contacts (:mod:`rankorder.experiments.taxels`); the sweeps are the same.

Timing: the finger follows the surface. The path length between two
readings is the 3-D distance between their hits when both hit, otherwise
the commanded planar step. A contact's onset is the path length travelled
since the first contact divided by the executed speed (commanded speed
times ``exp(N(0, velocity_noise))`` per move), so the LatencyDecoder's
``v * dt`` is the planar displacement only on flat ground at exact speed.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from rankorder import validation as check
from rankorder.experiments import taxels
from rankorder.experiments.taxels import TaxelPad
from rankorder.experiments.tasks import Traversals, motor_onsets

#: name -> (file in pybullet_data, up axis of the file). Units differ per file (the mug is in metres,
#: the random objects are ~7 units wide): normalisation removes them.
MESHES: dict[str, tuple[str, str]] = {
    "mug": ("objects/mug.obj", "z"),
    "duck": ("duck.obj", "y"),          # the COLLADA duck: y-up
    "bunny": ("bunny.obj", "z"),
    "soccerball": ("soccerball.obj", "z"),
    "torus": ("torus/torus_textured.obj", "y"),  # ring in the x-z plane: y-up
    "lego": ("lego/lego.obj", "z"),
    "teddy": ("teddy2_VHACD_CHs.obj", "z"),
}
N_RANDOM = 1000  # random_urdfs/000 ... 999
SIZE = 10.0      # world units of an object's largest extent
FEATURES = ("flatness", "convexity", "concavity", "edge", "slope")
RING = 6
SCALE = 0.15
MAX_BATCH = 16383  # rays per rayTestBatch call: pybullet 3.2.7 returns 16383 results for 16384 rays


def object_names(n: int) -> tuple[str, ...]:
    """The first ``n`` objects: the named meshes, then random_urdfs/000, 001, ..."""
    n = check.count(n, "objects")
    limit = len(MESHES) + N_RANDOM
    if n > limit:
        raise check.RankorderError(f"objects must be <= {limit}, got {n}")
    names = list(MESHES)[:n]
    names += [f"random{i:03d}" for i in range(n - len(names))]
    return tuple(names)


def _mesh_file(name: str) -> tuple[str, str]:
    import pybullet_data

    if name in MESHES:
        rel, up = MESHES[name]
    elif name.startswith("random") and name[6:].isdigit() and int(name[6:]) < N_RANDOM:
        i = int(name[6:])
        rel, up = f"random_urdfs/{i:03d}/{i:03d}.obj", "z"
    else:
        raise check.RankorderError(f"unknown tactile object {name!r}; known: {', '.join(MESHES)}, random000-"
                                   f"random{N_RANDOM - 1:03d}")
    path = os.path.join(pybullet_data.getDataPath(), rel)
    if not os.path.exists(path):
        raise check.RankorderError(f"tactile object {name!r}: mesh file {path} not found")
    return path, up


_LOCK = threading.Lock()  # one pybullet client per process; sweeps of one object run under the lock


@lru_cache(maxsize=1)
def _client() -> int:
    import pybullet as p

    return p.connect(p.DIRECT)


class _Scene:
    """One normalised mesh loaded alone in the process's DIRECT client."""

    def __init__(self, name: str):
        import pybullet as p

        self.p = p
        self.cid = _client()
        path, up = _mesh_file(name)
        self.orn = p.getQuaternionFromEuler([np.pi / 2, 0, 0] if up == "y" else [0, 0, 0])
        body = self._load(path, 1.0, [0, 0, 0])
        lo, hi = (np.array(v) for v in p.getAABB(body, physicsClientId=self.cid))
        p.removeBody(body, physicsClientId=self.cid)
        extent = float(np.max(hi - lo))
        if not extent > 0:
            raise check.RankorderError(f"tactile object {name!r} has an empty bounding box")
        scale = SIZE / extent
        self.body = self._load(path, scale, list(-scale * (lo + hi) / 2))

    def _load(self, path: str, scale: float, pos: list) -> int:
        p = self.p
        shape = p.createCollisionShape(p.GEOM_MESH, fileName=path, meshScale=[scale] * 3,
                                       flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=self.cid)
        if shape < 0:
            raise check.RankorderError(f"pybullet could not load mesh {path}")
        return p.createMultiBody(0, shape, basePosition=pos, baseOrientation=self.orn, physicsClientId=self.cid)

    def close(self) -> None:
        self.p.removeBody(self.body, physicsClientId=self.cid)

    def cast(self, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rays from ``starts`` to ``ends`` (m, 3): hit mask (m,), first hit points and normals (m, 3)."""
        hits, pts, nrm = [], [], []
        for i in range(0, len(starts), MAX_BATCH):
            res = self.p.rayTestBatch(starts[i:i + MAX_BATCH].tolist(), ends[i:i + MAX_BATCH].tolist(),
                                      physicsClientId=self.cid)
            hits.append(np.array([r[0] == self.body for r in res], dtype=bool))
            pts.append(np.array([r[3] for r in res], dtype=float).reshape(-1, 3))
            nrm.append(np.array([r[4] for r in res], dtype=float).reshape(-1, 3))
        return np.concatenate(hits), np.concatenate(pts), np.concatenate(nrm)

    def cast_down(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vertical rays at ``xy`` (..., 2): hit mask, hit points (..., 3), normals (..., 3)."""
        flat = xy.reshape(-1, 2)
        hit, pts, nrm = self.cast(np.column_stack([flat, np.full(len(flat), SIZE)]),
                                  np.column_stack([flat, np.full(len(flat), -SIZE)]))
        shape = xy.shape[:-1]
        return hit.reshape(shape), pts.reshape(shape + (3,)), nrm.reshape(shape + (3,))


def surface_features(p0: np.ndarray, n0: np.ndarray, hit: np.ndarray, pts: np.ndarray, probe: float) -> np.ndarray:
    """The five features from a contact (p0, n0: (..., 3)) and its ring (hit (..., R), pts (..., R, 3))."""
    n0 = n0 / np.maximum(np.linalg.norm(n0, axis=-1, keepdims=True), 1e-12)
    d = np.einsum("...rk,...k->...r", pts - p0[..., None, :], n0) / probe
    d = np.where(hit, np.clip(d, -1.0, 1.0), -1.0)
    mean = d.mean(axis=-1)
    return np.stack([np.exp(-np.sqrt((d ** 2).mean(axis=-1)) / SCALE),
                     np.tanh(np.maximum(-mean, 0) / SCALE),
                     np.tanh(np.maximum(mean, 0) / SCALE),
                     np.tanh(d.std(axis=-1) / SCALE),
                     1.0 - np.abs(n0[..., 2])], axis=-1)


#: what the fingertip reads at a contact: ``ring``, the five surface features from a ring of probe rays;
#: ``taxels``, a pressure array on the fingertip pad (:mod:`rankorder.experiments.taxels`)
SENSORS = ("ring", "taxels")


def check_sensor(kind: str) -> str:
    if not isinstance(kind, str) or kind not in SENSORS:
        raise check.RankorderError(f"sensor must be one of {', '.join(SENSORS)}, got {kind!r}")
    return kind


@dataclass(frozen=True)
class Sensor:
    """The fingertip: what it reads (``kind``, ``pad``), reading spacing, fine profile step and probe radius
    (world units), speed, noise."""

    spacing: float = 0.6
    profile_step: float = 0.1
    probe: float = 0.3
    velocity: float = 10.0
    velocity_noise: float = 0.05
    offset: float = 0.3     # lateral offset of a sweep line, uniform in +-offset * SIZE
    readings: int = 25      # readings per sweep line; the line is centred on the object
    kind: str = "ring"
    pad: TaxelPad = TaxelPad()

    def __post_init__(self) -> None:
        check_sensor(self.kind)
        for name in ("spacing", "profile_step", "probe", "velocity"):
            check.positive(getattr(self, name), name)
        check.in_range(self.velocity_noise, "velocity_noise", 0.0, np.inf, hi_open=True)
        check.in_range(self.offset, "offset", 0.0, 0.5)
        check.count(self.readings, "readings", minimum=2)
        ratio = self.spacing / self.profile_step
        if abs(ratio - round(ratio)) > 1e-9:
            raise check.RankorderError(f"spacing must be a multiple of profile_step ({self.profile_step}), "
                                       f"got {self.spacing}")


def sweep_object(name: str, n: int, k: int, rng: np.random.Generator, sensor: Sensor = Sensor(),
                 directions: tuple[float, float] | list[tuple[float, float]] = (0.0, 2 * np.pi),
                 label: int = 0) -> Traversals:
    """``n`` sweeps of ``k`` contacts over one object; directions uniform in the given sector(s) (rad)."""
    n = check.count(n, "sweeps")
    k = check.count(k, "k", minimum=2)
    sectors = [directions] if np.ndim(directions[0]) == 0 else list(directions)
    sub = int(round(sensor.spacing / sensor.profile_step))
    fine = (sensor.readings - 1) * sub + 1
    s = (np.arange(fine) - (fine - 1) / 2) * sensor.profile_step
    angles = np.linspace(0, 2 * np.pi, RING, endpoint=False)
    ring = sensor.probe * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    with _LOCK:
        scene = _Scene(name)
        try:
            got, tries = [], 0
            while sum(len(g[0]) for g in got) < n:
                tries += 1
                if tries > 50:
                    raise check.RankorderError(f"tactile object {name!r} gives fewer than k={k} contacts per sweep "
                                               f"(spacing {sensor.spacing}); use a smaller k or spacing")
                m = 2 * n
                sec = np.asarray(sectors)[rng.integers(0, len(sectors), m)]
                theta = rng.uniform(sec[:, 0], sec[:, 1])
                u = rng.uniform(-sensor.offset, sensor.offset, m) * SIZE
                dirv = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
                perp = np.stack([-dirv[:, 1], dirv[:, 0]], axis=-1)
                xy = u[:, None, None] * perp[:, None] + s[None, :, None] * dirv[:, None]      # (m, fine, 2)
                hit, pts, nrm = scene.cast_down(xy)
                step = np.where(hit[:, 1:] & hit[:, :-1], np.linalg.norm(np.diff(pts, axis=1), axis=-1),
                                sensor.profile_step)
                travelled = np.concatenate([np.zeros((m, 1)), np.cumsum(step, axis=1)], axis=1)
                rhit = hit[:, ::sub]
                ok = np.flatnonzero(rhit.sum(axis=1) >= k)
                if ok.size == 0:
                    continue
                # the first k contacts of each usable sweep: reading indices in order
                order = np.argsort(~rhit[ok], axis=1, kind="stable")[:, :k] * sub  # fine indices of contacts
                rows = ok[:, None]
                got.append((theta[ok], xy[rows, order], pts[rows, order], nrm[rows, order],
                            travelled[rows, order]))
            theta, cxy, p0, n0, dist = (np.concatenate([g[i] for g in got])[:n] for i in range(5))
            if sensor.kind == "taxels":
                # read noise from a child stream: the sweeps (and the onsets) are those of the ring sensor
                feats = taxels.pressures(lambda a, b: scene.cast(a, b)[:2], p0, n0, sensor.pad, rng.spawn(1)[0])
            else:
                rhit, rpts, _ = scene.cast_down(cxy[:, :, None, :] + ring)
        finally:
            scene.close()
    if sensor.kind == "ring":
        feats = surface_features(p0, n0, rhit, rpts, sensor.probe)
    onsets = motor_onsets(np.diff(dist, axis=1), sensor.velocity, sensor.velocity_noise, rng)
    return Traversals(feats, p0, onsets, np.repeat(theta[:, None], k - 1, axis=1), np.full(n, label),
                      np.zeros(n, int), sensor.velocity)


def sweeps(names: tuple[str, ...], n: int, k: int, rng: np.random.Generator, sensor: Sensor = Sensor(),
           directions=(0.0, 2 * np.pi)) -> Traversals:
    """``n`` sweeps per object, labels = position in ``names``."""
    from rankorder.experiments.tasks import concat

    return concat([sweep_object(nm, n, k, rng, sensor, directions, label=i) for i, nm in enumerate(names)])
