"""pybullet_data and robosuite meshes in Monty's MuJoCo object layout, built once and cached.

Each object becomes ``<root>/<name>/{textured.obj, texture_map.png, metadata.json}``,
the layout ``tbp.monty.simulators.mujoco.MuJoCoSimulator`` loads from its
``data_path``. The mesh is recentred on its bounding-box centre, turned so that
its up axis is MuJoCo-world y (Monty's convention), and scaled so that its
largest extent is :data:`SIZE_M`; ``mtllib``/``usemtl`` lines are dropped.
An object keeps its own texture (the ``map_Kd`` image its material file
names, mapped through the file's own UV coordinates) wherever it has one;
an object without one gets the one-colour :data:`COLOUR`.

Sources: pybullet_data's named meshes and ``random_urdfs`` (:data:`MESHES`),
and robosuite 1.5.2's household meshes (:data:`ROBOSUITE`; only its files are
read, nothing of robosuite is imported or run).

The output depends only on the source files and :data:`VERSION`: the cache key
is a hash of them, and files are written to a temporary directory, then renamed.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import struct
import tempfile
import zlib
from pathlib import Path

import numpy as np

from rankorder.errors import RankorderError

VERSION = 2
SIZE_M = 0.12                 # largest extent of every object, metres
COLOUR = (150, 150, 150)      # the RGB colour of an object without a texture of its own
#: name -> (file in pybullet_data, up axis of the file)
MESHES: dict[str, tuple[str, str]] = {
    "mug": ("objects/mug.obj", "z"),
    "duck": ("duck.obj", "y"),
    "bunny": ("bunny.obj", "z"),
    "torus": ("torus/torus_textured.obj", "y"),
    "lego": ("lego/lego.obj", "z"),
    "soccerball": ("soccerball.obj", "z"),
    "teddy": ("teddy2_VHACD_CHs.obj", "z"),
}
#: name -> (file under robosuite's models/assets/objects/meshes, up axis)
ROBOSUITE: dict[str, tuple[str, str]] = {
    name: (f"{name}.obj", "z") for name in ("bottle", "bread", "can", "cereal", "lemon", "milk")
}
#: the ten distinct objects of ``--protocol 10distinctobj`` (docs/monty.md says why these)
DISTINCT_10 = ("mug", "duck", "bunny", "torus", "lego", "soccerball", "bread", "can", "cereal", "lemon")
N_RANDOM = 1000
METADATA = {"refpos": [0.0, 0.0, 0.0], "refquat": [1.0, 0.0, 0.0, 0.0], "scale": [1.0, 1.0, 1.0]}


def pybullet_data_path() -> Path:
    try:
        import pybullet_data
    except ImportError as e:  # pragma: no cover - both environments carry pybullet
        raise RankorderError("pybullet_data is not installed (pip install pybullet)") from e
    return Path(pybullet_data.getDataPath())


def robosuite_meshes_path() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("robosuite")
    if spec is None or not spec.origin:
        raise RankorderError("robosuite is not installed in the Monty environment (make monty installs it)")
    return Path(spec.origin).parent / "models" / "assets" / "objects" / "meshes"


def source_file(name: str, data_root: Path | None = None) -> tuple[Path, str]:
    """The source file and up axis of object ``name`` (a named mesh, a robosuite mesh or ``randomNNN``)."""
    if name in ROBOSUITE:
        rel, up = ROBOSUITE[name]
        path = robosuite_meshes_path() / rel
        if not path.is_file():
            raise RankorderError(f"Monty object {name!r}: mesh file {path} not found")
        return path, up
    if name in MESHES:
        rel, up = MESHES[name]
    elif name.startswith("random") and name[6:].isdigit() and len(name) == 9 and int(name[6:]) < N_RANDOM:
        i = int(name[6:])
        rel, up = f"random_urdfs/{i:03d}/{i:03d}.obj", "z"
    else:
        raise RankorderError(f"unknown Monty object {name!r}; known: {', '.join([*MESHES, *ROBOSUITE])}, "
                             f"random000-random{N_RANDOM - 1:03d}")
    path = (data_root or pybullet_data_path()) / rel
    if not path.is_file():
        raise RankorderError(f"Monty object {name!r}: mesh file {path} not found")
    return path, up


def _png(rgb: tuple[int, int, int], size: int = 8) -> bytes:
    """A ``size`` x ``size`` one-colour RGB PNG (stdlib only, byte-identical every time)."""
    row = b"\x00" + bytes(rgb) * size
    raw = row * size

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")


def texture_file(obj: Path) -> Path | None:
    """The image the OBJ's material file names as ``map_Kd``, if the OBJ has UVs and that image is a PNG."""
    text = obj.read_text(errors="replace")
    if not any(ln.startswith("vt ") for ln in text.splitlines()):
        return None
    for ln in text.splitlines():
        if ln.startswith("mtllib "):
            mtl = obj.parent / ln.split(None, 1)[1].strip()
            if not mtl.is_file():
                return None
            for m in mtl.read_text(errors="replace").splitlines():
                if m.strip().startswith("map_Kd "):
                    png = (mtl.parent / m.strip().split(None, 1)[1].strip()).resolve()
                    return png if png.suffix.lower() == ".png" and png.is_file() else None
    return None


def _up_to_y(up: str) -> np.ndarray:
    if up == "y":
        return np.eye(3)
    # z-up -> y-up: rotate -90 degrees about x (x, y, z) -> (x, z, -y)
    return np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])


def normalised_obj(text: str, up: str) -> str:
    """The OBJ ``text`` recentred, turned y-up and scaled to :data:`SIZE_M`, without materials."""
    lines = text.splitlines()
    verts = [ln for ln in lines if ln.startswith("v ")]
    if not verts:
        raise RankorderError("mesh has no vertices")
    v = np.array([[float(x) for x in ln.split()[1:4]] for ln in verts])
    rot = _up_to_y(up)
    v = v @ rot.T
    lo, hi = v.min(axis=0), v.max(axis=0)
    extent = float(np.max(hi - lo))
    if not extent > 0:
        raise RankorderError("mesh has an empty bounding box")
    v = (v - (lo + hi) / 2) * (SIZE_M / extent)
    out, iv = [], 0
    for ln in lines:
        if ln.startswith("v "):
            out.append("v {:.6f} {:.6f} {:.6f}".format(*v[iv]))
            iv += 1
        elif ln.startswith("vn "):
            n = rot @ np.array([float(x) for x in ln.split()[1:4]])
            out.append("vn {:.6f} {:.6f} {:.6f}".format(*n))
        elif ln.startswith(("vt ", "f ")):
            out.append(ln.strip())
    return "\n".join(out) + "\n"


def cache_root(repo_cache: Path | None = None) -> Path:
    base = repo_cache or Path(os.environ.get("RANKORDER_CACHE", Path.cwd() / ".cache"))
    return base / "monty" / "objects"


def build(names: list[str], root: Path | None = None, data_root: Path | None = None) -> Path:
    """Build (or reuse) every object in ``names``; returns the ``data_path`` directory for MuJoCo."""
    root = root or cache_root()
    keyed = []
    for name in names:
        path, up = source_file(name, data_root)
        texture = texture_file(path)
        image = texture.read_bytes() if texture else b""
        digest = hashlib.sha256(path.read_bytes() + image + f"{VERSION}{up}{SIZE_M}{COLOUR}".encode()).hexdigest()[:16]
        keyed.append((name, path, up, image, digest))
    key = hashlib.sha256("".join(d for *_, d in sorted(keyed)).encode()).hexdigest()[:12]
    data_path = root / key
    for name, path, up, image, digest in keyed:
        target = data_path / name
        stamp = target / "metadata.json"
        if stamp.is_file():
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=target.parent))
        try:
            (tmp / "textured.obj").write_text(normalised_obj(path.read_text(errors="replace"), up))
            (tmp / "texture_map.png").write_bytes(image or _png(COLOUR))
            (tmp / "metadata.json").write_text(json.dumps(METADATA) + "\n")
            (tmp / "source.json").write_text(json.dumps({"file": str(path.relative_to(path.parents[1]))
                                                         if name.startswith("random") else path.name,
                                                         "up": up, "size_m": SIZE_M, "textured": bool(image),
                                                         "sha": digest}) + "\n")
            try:
                os.rename(tmp, target)
            except OSError:  # built concurrently by another process: keep theirs
                shutil.rmtree(tmp, ignore_errors=True)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    return data_path
