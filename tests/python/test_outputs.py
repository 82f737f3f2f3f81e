"""Mesh.save by extension (io/mesh_format.rs): every output format read back by an
independent reader, trimesh, with the same vertices, triangles and coordinates."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import rangefuse

trimesh = pytest.importorskip("trimesh")

REPO = Path(__file__).resolve().parents[2]

#: float32 positions read back as float64: equal up to the f32 rounding.
F32_TOL = dict(rtol=1e-6, atol=1e-7)


@pytest.fixture(scope="module")
def mesh() -> rangefuse.Mesh:
    """A small reconstruction: one bunny scan at a coarse voxel (a few thousand
    triangles)."""
    scans = rangefuse.load(REPO / "data" / "bunny" / "bun000.ply")
    m = rangefuse.reconstruct(scans, voxel=0.002)
    assert len(m) > 1000
    return m


def _load(path: Path):
    """The mesh trimesh reads from ``path``: process=False, so that no vertex is merged
    or reordered; a glTF scene's one geometry with its node's transform applied (not
    trimesh's force="mesh", which drops the file's normals)."""
    loaded = trimesh.load(path, process=False)
    if isinstance(loaded, trimesh.Scene):
        (node,) = loaded.graph.nodes_geometry
        transform, name = loaded.graph[node]
        geometry = loaded.geometry[name]
        # rangefuse's node transform is a translation at most: normals stay as read.
        assert np.allclose(transform[:3, :3], np.eye(3))
        return SimpleNamespace(
            vertices=geometry.vertices + transform[:3, 3],
            faces=geometry.faces,
            vertex_normals=geometry.vertex_normals,
        )
    return loaded


@pytest.mark.parametrize(
    "name, ascii",
    [("m.ply", False), ("m-ascii.PLY", True), ("m.obj", False), ("m.off", False), ("m.glb", False)],
)
def test_shared_vertex_formats_read_back(tmp_path: Path, mesh: rangefuse.Mesh, name: str, ascii: bool) -> None:
    out = tmp_path / name
    mesh.save(out, ascii=ascii)
    back = _load(out)
    assert back.vertices.shape == mesh.vertices.shape
    assert back.faces.shape == mesh.faces.shape
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_allclose(back.vertices, mesh.vertices, **F32_TOL)
    if name.endswith((".obj", ".glb")):
        # The MLS normals, not normals trimesh computed.
        np.testing.assert_allclose(back.vertex_normals, mesh.normals, atol=1e-6)
    # Nothing else left beside the output (no temporary).
    assert [p.name for p in tmp_path.iterdir()] == [name]


def test_ascii_and_binary_ply_hold_the_same_mesh(tmp_path: Path, mesh: rangefuse.Mesh) -> None:
    mesh.save(tmp_path / "b.ply")
    mesh.save(tmp_path / "a.ply", ascii=True)
    assert (tmp_path / "a.ply").read_bytes().startswith(b"ply\nformat ascii 1.0\n")
    assert (tmp_path / "b.ply").read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")
    a, b = _load(tmp_path / "a.ply"), _load(tmp_path / "b.ply")
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)


def test_stl_holds_the_same_triangles(tmp_path: Path, mesh: rangefuse.Mesh) -> None:
    out = tmp_path / "m.STL"
    mesh.save(out)
    back = _load(out)
    # STL has no shared vertices: compare the triangles' corners.
    assert len(back.faces) == len(mesh.faces)
    np.testing.assert_allclose(back.vertices[back.faces], mesh.vertices[mesh.faces], **F32_TOL)
    # The facet normals are the triangles' own, outward.
    v = mesh.vertices[mesh.faces]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    np.testing.assert_allclose(back.face_normals, n, atol=1e-4)


def test_glb_is_a_valid_gltf_container(tmp_path: Path, mesh: rangefuse.Mesh) -> None:
    import json
    import struct

    out = tmp_path / "m.glb"
    mesh.save(out)
    data = out.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    n, kind = struct.unpack_from("<I4s", data, 12)
    assert kind == b"JSON" and n % 4 == 0
    doc = json.loads(data[20 : 20 + n])
    m, kind = struct.unpack_from("<I4s", data, 20 + n)
    assert kind == b"BIN\x00" and m % 4 == 0 and 28 + n + m == len(data)
    prim = doc["meshes"][0]["primitives"][0]
    assert set(prim["attributes"]) == {"POSITION", "NORMAL"}
    pos = doc["accessors"][prim["attributes"]["POSITION"]]
    np.testing.assert_allclose(pos["min"], mesh.vertices.min(0), **F32_TOL)
    np.testing.assert_allclose(pos["max"], mesh.vertices.max(0), **F32_TOL)
    assert doc["accessors"][prim["indices"]]["componentType"] == 5125  # UNSIGNED_INT


def test_an_unknown_extension_or_ascii_elsewhere_is_refused_before_writing(
    tmp_path: Path, mesh: rangefuse.Mesh
) -> None:
    for name in ("m.vrml", "m.gltf", "m"):
        with pytest.raises(rangefuse.UnsupportedOutputError, match=r"expected \.ply, \.obj, \.stl, \.off or \.glb") as e:
            mesh.save(tmp_path / name)
        assert name in str(e.value) and "\n" not in str(e.value)
        assert isinstance(e.value, ValueError) and isinstance(e.value, rangefuse.RangefuseError)
    with pytest.raises(rangefuse.ParameterError, match="ascii applies to .ply outputs only"):
        mesh.save(tmp_path / "m.obj", ascii=True)
    with pytest.raises(OSError, match="cannot write"):
        mesh.save(tmp_path / "no" / "such" / "m.glb")
    assert list(tmp_path.iterdir()) == []


def test_distributed_refuses_an_unknown_output_before_any_task(tmp_path: Path) -> None:
    import rangefuse.distributed

    # No client is needed: the output is judged first.
    with pytest.raises(rangefuse.UnsupportedOutputError, match="m.vrml"):
        rangefuse.distributed.reconstruct(["missing.conf"], tmp_path / "m.vrml", client=None)
    assert list(tmp_path.iterdir()) == []


def test_georeferenced_meshes_keep_their_precision_where_the_format_can(tmp_path: Path, ply) -> None:
    # One bunny scan moved 10^6 m away: stored relative to a scan-set origin, written in
    # world coordinates (f64 in PLY and OBJ; GLB relative to a node translation).
    offset = np.array([1.0e6, 2.0e6, 5.0e5])
    world = rangefuse.load(REPO / "data" / "bunny" / "bun000.ply")[0].world_points()[::2] + offset
    scans = rangefuse.load(ply(tmp_path / "far.ply", world.tolist(), double=True))
    assert scans.origin != (0.0, 0.0, 0.0)
    mesh = rangefuse.reconstruct(scans, voxel=0.002)
    v = mesh.vertices
    assert np.abs(v - offset).max() < 1.0
    for name, tol in (("g.ply", 1e-9), ("g.obj", 1e-9), ("g.glb", 1e-6)):
        mesh.save(tmp_path / name)
        back = _load(tmp_path / name)
        np.testing.assert_array_equal(back.faces, mesh.faces)
        assert np.abs(back.vertices - v).max() < tol, name
    # STL stores f32 only: within f32 rounding at 2 * 10^6 (0.125 m).
    mesh.save(tmp_path / "g.stl")
    back = _load(tmp_path / "g.stl")
    assert np.abs(back.vertices[back.faces] - v[mesh.faces]).max() <= 0.125
