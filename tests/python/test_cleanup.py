"""rangefuse.reconstruct's clean-up (trim, min_component, target_faces) and weight
keywords, on one bunny scan."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rangefuse

REPO = Path(__file__).resolve().parents[2]


def _edges(faces: np.ndarray) -> dict[tuple[int, int], int]:
    count: dict[tuple[int, int], int] = {}
    for a, b in np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]):
        k = (int(min(a, b)), int(max(a, b)))
        count[k] = count.get(k, 0) + 1
    return count


def test_clean_up_keywords_and_report() -> None:
    scans = rangefuse.load(REPO / "data" / "bunny" / "bun000.ply")
    full = rangefuse.reconstruct(scans, voxel=0.001, align="off")
    mesh, report = rangefuse.reconstruct(
        scans,
        voxel=0.001,
        align="off",
        trim=5.0,
        min_component=0.01,
        target_faces=3000,
        return_report=True,
    )
    c = report["cleanup"]
    assert c["trim"]["percent"] == 5.0 and c["trim"]["faces_removed"] > 0
    assert c["components"]["fraction"] == 0.01
    assert c["components"]["components"] - c["components"]["removed"] >= 1
    s = c["simplify"]
    assert s["target"] == 3000 and s["faces_after"] == len(mesh)
    assert abs(len(mesh) - 3000) <= 30
    assert len(mesh) < len(full)
    # Manifold: every edge has one or two triangles.
    assert max(_edges(mesh.faces).values()) <= 2
    # Without clean-up, the report says so.
    _, plain = rangefuse.reconstruct(scans, voxel=0.001, align="off", return_report=True)
    assert plain["cleanup"] == {"trim": None, "components": None, "simplify": None}


def test_weight_keywords_reach_the_weights() -> None:
    scans = rangefuse.load(REPO / "data" / "bunny" / "bun000.ply")
    a = rangefuse.reconstruct(scans, voxel=0.001, align="off")
    b = rangefuse.reconstruct(
        scans,
        voxel=0.001,
        align="off",
        border="points",
        k=12,
        blend=4.0,
        floor=0.01,
        density="area",
        coherence=False,
        confidence=False,
    )
    assert a.vertices.shape != b.vertices.shape or not np.array_equal(a.vertices, b.vertices)


def test_clean_up_and_weight_errors() -> None:
    scans = rangefuse.load(REPO / "data" / "bunny" / "bun000.ply")
    with pytest.raises(rangefuse.ParameterError, match="trim cannot be used with min_quality"):
        rangefuse.reconstruct(scans, trim=5.0, min_quality=0.1)
    with pytest.raises(rangefuse.ParameterError, match="parameter trim = 100"):
        rangefuse.reconstruct(scans, trim=100.0)
    with pytest.raises(rangefuse.ParameterError, match="parameter min_component = 2"):
        rangefuse.reconstruct(scans, min_component=2.0)
    with pytest.raises(rangefuse.ParameterError, match="parameter target_faces = 0"):
        rangefuse.reconstruct(scans, target_faces=0)
    with pytest.raises(rangefuse.ParameterError, match="blend cannot be used with blend_world"):
        rangefuse.reconstruct(scans, blend=4.0, blend_world=0.002)
    with pytest.raises(rangefuse.ParameterError, match="density_h needs density='paper'"):
        rangefuse.reconstruct(scans, density_h=3.0)
    with pytest.raises(rangefuse.ParameterError, match="border"):
        rangefuse.reconstruct(scans, border="grid")  # type: ignore[arg-type]
