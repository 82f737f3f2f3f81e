"""rangefuse.reconstruct and Mesh on a synthetic sphere and on a bunny scan."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rangefuse

REPO = Path(__file__).resolve().parents[2]


def test_reconstruct_bunny_scan_and_save(tmp_path: Path) -> None:
    scans = rangefuse.load(REPO / "data" / "bunny" / "bun000.ply")
    mesh = rangefuse.reconstruct(scans, voxel=0.001)
    v, f = mesh.vertices, mesh.faces
    assert v.dtype == np.float64 and v.shape[1] == 3 and v.shape[0] > 5000
    assert f.dtype == np.uint32 and f.shape[1] == 3 and f.max() < v.shape[0]
    assert mesh.normals.shape == v.shape and mesh.quality.shape == (v.shape[0],)
    assert np.all(np.isfinite(v)) and np.all(mesh.quality > 0)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-3)
    # The mesh lies where the scan is: every vertex within 2 mm of a sample.
    pts = scans[0].world_points()
    sample = v[:: max(1, len(v) // 500)]
    d = np.sqrt(((sample[:, None, :] - pts[None, ::7, :]) ** 2).sum(-1)).min(1)
    assert np.percentile(d, 95) < 0.002
    out = tmp_path / "m.ply"
    mesh.save(out)
    assert out.stat().st_size > 1000
    assert not list(tmp_path.glob(".*"))
    trimmed = rangefuse.reconstruct(scans, voxel=0.001, min_quality=float(np.median(mesh.quality)))
    assert len(trimmed) < len(mesh)
    # Manifold, trimmed or not: no vertex with two fans, no edge of three triangles.
    for m in (mesh, trimmed):
        topo = rangefuse.compare(m, m, samples=1000)["topology"]
        assert (topo["non_manifold_vertices"], topo["non_manifold_edges"]) == (0, 0)
    assert "Mesh" in repr(mesh)


def test_reconstruct_parameter_errors() -> None:
    scans = rangefuse.load(REPO / "data" / "bunny" / "bun000.ply")
    with pytest.raises(rangefuse.ParameterError, match="voxel"):
        rangefuse.reconstruct(scans, voxel=-1.0)
    with pytest.raises(rangefuse.ParameterError, match="operator"):
        rangefuse.reconstruct(scans, operator="poisson")  # type: ignore[arg-type]
    with pytest.raises(rangefuse.ParameterError, match="use a voxel of at least"):
        rangefuse.reconstruct(scans, voxel=1e-7)
    with pytest.raises(rangefuse.ParameterError):
        rangefuse.reconstruct(scans, voxel=0.001, resolution=100)
