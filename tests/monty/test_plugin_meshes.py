"""pybullet_data and robosuite meshes in Monty's MuJoCo layout: deterministic, their own textures, normalised."""

import json

import numpy as np
import pytest

from rankorder.errors import RankorderError
from rankorder.monty import meshes


def _vertices(path):
    return np.array([[float(x) for x in ln.split()[1:4]] for ln in path.read_text().splitlines() if ln.startswith("v ")])


def test_build_is_deterministic_and_cached(tmp_path):
    a = meshes.build(["mug", "duck"], root=tmp_path / "a")
    b = meshes.build(["duck", "mug"], root=tmp_path / "b")
    assert a.name == b.name
    for name in ("mug", "duck"):
        for f in ("textured.obj", "texture_map.png", "metadata.json"):
            assert (a / name / f).read_bytes() == (b / name / f).read_bytes()
    stamp = (a / "mug" / "textured.obj").stat().st_mtime_ns
    assert meshes.build(["mug", "duck"], root=tmp_path / "a") == a
    assert (a / "mug" / "textured.obj").stat().st_mtime_ns == stamp


def test_every_object_is_normalised_and_keeps_its_own_texture(tmp_path):
    names = list(meshes.DISTINCT_10)
    d = meshes.build(names, root=tmp_path)
    grey = meshes._png(meshes.COLOUR)
    for n in names:
        v = _vertices(d / n / "textured.obj")
        ext = v.max(0) - v.min(0)
        assert np.isclose(ext.max(), meshes.SIZE_M, atol=2e-6)
        assert np.allclose((v.max(0) + v.min(0)) / 2, 0, atol=2e-6)
        assert "mtllib" not in (d / n / "textured.obj").read_text()
        assert json.loads((d / n / "metadata.json").read_text()) == meshes.METADATA
        source, _ = meshes.source_file(n)
        texture = meshes.texture_file(source)
        png = (d / n / "texture_map.png").read_bytes()
        # the file's own map_Kd image where it has one (and UVs to map it), else the one colour
        assert png == (texture.read_bytes() if texture else grey)
        assert json.loads((d / n / "source.json").read_text())["textured"] == (texture is not None)
    textured = {n for n in names if meshes.texture_file(meshes.source_file(n)[0])}
    assert {"duck", "soccerball", "bread", "can", "cereal", "lemon"} <= textured
    assert "mug" not in textured  # pybullet's mug has no UVs


def test_a_texture_without_uvs_is_not_used(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl a\nmap_Kd t.png\n")
    (tmp_path / "t.png").write_bytes(meshes._png((1, 2, 3)))
    (tmp_path / "a.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert meshes.texture_file(tmp_path / "a.obj") is None
    (tmp_path / "b.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    assert meshes.texture_file(tmp_path / "b.obj") == (tmp_path / "t.png").resolve()


def test_z_up_files_are_turned_to_y_up():
    obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 4\nf 1 2 3\n"
    v = np.array([[float(x) for x in ln.split()[1:]] for ln in meshes.normalised_obj(obj, "z").splitlines()
                  if ln.startswith("v ")])
    assert np.argmax(v.max(0) - v.min(0)) == 1  # the tall z axis is now y


def test_unknown_object_is_a_user_error():
    with pytest.raises(RankorderError, match="unknown Monty object 'teapot'"):
        meshes.source_file("teapot")
