"""rangefuse.reconstruct with the sharp-feature options: operator="rimls" (robust
implicit MLS) and extractor="emc" (Extended Marching Cubes), on a simulated cube."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rangefuse


def cube(half: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """The cube [-half, half]^3: float64 (8, 3) vertices, int64 (12, 3) outward faces."""
    v = np.array([[x, y, z] for z in (-half, half) for y in (-half, half) for x in (-half, half)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    f = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return v, np.array(f, dtype=np.int64)


@pytest.fixture(scope="module")
def scans(tmp_path_factory: pytest.TempPathFactory) -> rangefuse.ScanSet:
    out = tmp_path_factory.mktemp("sharp") / "sim"
    v, f = cube()
    rangefuse.simulate((v, f), out, views=6, width=120, height=90, noise=0.001 * np.sqrt(3.0), seed=7)
    return rangefuse.load(out / "scans.conf")


def test_rimls_with_emc_is_closer_to_the_cube_than_the_defaults(scans: rangefuse.ScanSet) -> None:
    truth = cube()
    default = rangefuse.reconstruct(scans)
    sharp = rangefuse.reconstruct(scans, operator="rimls", extractor="emc")
    d = rangefuse.compare(default, truth, samples=20_000)
    s = rangefuse.compare(sharp, truth, samples=20_000)
    print(f"cube: hausdorff default {d['hausdorff']:.5f}, rimls + emc {s['hausdorff']:.5f}")
    assert s["hausdorff"] < 0.6 * d["hausdorff"]
    assert s["chamfer"] < d["chamfer"]
    assert s["topology"]["non_manifold_edges"] == 0
    assert s["topology"]["non_manifold_vertices"] == 0
    assert d["topology"]["non_manifold_vertices"] == 0
    # Extended Marching Cubes adds vertices on the edges: more vertices than Marching
    # Cubes over the same field.
    mc = rangefuse.reconstruct(scans, operator="rimls", extractor="mc")
    assert len(sharp.vertices) > len(mc.vertices)
    tuned = rangefuse.reconstruct(
        scans, operator="rimls", extractor="emc", sigma_r=1.0, sigma_n=0.5, rimls_iterations=2, feature_angle=40.0
    )
    assert len(tuned.faces) > 0


def test_sharp_options_are_checked(scans: rangefuse.ScanSet) -> None:
    with pytest.raises(rangefuse.ParameterError, match="extractor"):
        rangefuse.reconstruct(scans, extractor="dc")  # type: ignore[arg-type]
    with pytest.raises(rangefuse.ParameterError, match="operator"):
        rangefuse.reconstruct(scans, operator="apss")  # type: ignore[arg-type]
    with pytest.raises(rangefuse.ParameterError, match="sigma_r"):
        rangefuse.reconstruct(scans, sigma_r=1.0)
    with pytest.raises(rangefuse.ParameterError, match="feature_angle"):
        rangefuse.reconstruct(scans, feature_angle=30.0)
    with pytest.raises(rangefuse.ParameterError, match="parameter sigma_n"):
        rangefuse.reconstruct(scans, operator="rimls", sigma_n=-1.0)
    with pytest.raises(rangefuse.ParameterError, match="parameter feature_angle"):
        rangefuse.reconstruct(scans, extractor="emc", feature_angle=200.0)


def test_auto_finds_the_cube_edges_and_reports_them(scans: rangefuse.ScanSet, tmp_path: Path) -> None:
    """operator="auto", extractor="auto": the robust operator and Extended Marching
    Cubes where the normals say there is an edge, the counts in the report dict, the
    per-vertex ``feature`` property in the PLY; as close to the cube as rimls + emc."""
    truth = cube()
    sharp = rangefuse.reconstruct(scans, operator="rimls", extractor="emc")
    out = tmp_path / "auto.ply"
    auto, report = rangefuse.reconstruct(scans, operator="auto", extractor="auto", output=out, return_report=True)
    f = report["features"]
    print(f)
    assert f["seeds"] > 0 and f["marked_corners"] >= f["seeds"] and f["feature_cells"] > 0
    assert f["operator_corners"]["rimls"] == f["marked_corners"]
    assert f["operator_corners"]["surfel"] > f["operator_corners"]["rimls"]
    assert len(f["spread_percentiles"]) == 5 and f["spread"] == 0.03
    s = rangefuse.compare(sharp, truth, samples=20_000)
    a = rangefuse.compare(auto, truth, samples=20_000)
    print(f"cube: hausdorff rimls + emc {s['hausdorff']:.5f}, auto {a['hausdorff']:.5f}")
    assert a["hausdorff"] <= 1.1 * s["hausdorff"]
    assert a["topology"]["non_manifold_edges"] == 0
    assert b"property float feature" in out.read_bytes()[:2000]
    # Without auto, no feature figures.
    _, plain = rangefuse.reconstruct(scans, return_report=True)
    assert plain["features"] is None
    # The same option values and checks as the command line.
    with pytest.raises(rangefuse.ParameterError, match="feature_spread"):
        rangefuse.reconstruct(scans, feature_spread=0.05)
    with pytest.raises(rangefuse.ParameterError, match="parameter feature_spread"):
        rangefuse.reconstruct(scans, operator="auto", feature_spread=2.0)
    with pytest.raises(rangefuse.ParameterError, match="parameter feature_dilation"):
        rangefuse.reconstruct(scans, extractor="auto", feature_dilation=20)
    tuned = rangefuse.reconstruct(scans, extractor="auto", feature_split=0.1, feature_residual=0.1, feature_dilation=1)
    assert len(tuned.faces) > 0
