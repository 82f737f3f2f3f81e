"""ScanSet.from_arrays: range maps handed over as numpy arrays."""

from pathlib import Path

import numpy as np
import pytest

import rangefuse


def _organised_patch(rows: int, cols: int, z: float) -> np.ndarray:
    """A (rows, cols, 3) raster of a bumpy sheet seen from the scan frame's zero, with
    a hole of non-finite cells."""
    y, x = np.mgrid[0:rows, 0:cols].astype(np.float64)
    x, y = 0.002 * (x - cols / 2), 0.002 * (y - rows / 2)
    pts = np.stack([x, y, z + 0.01 * np.sin(40 * x) * np.cos(30 * y)], axis=-1)
    pts[5:9, 10:20] = np.nan
    return pts


def test_from_arrays_places_organised_scans_like_files(bunny_conf: Path) -> None:
    a = _organised_patch(60, 80, 0.5)
    b = _organised_patch(60, 80, 0.5)
    pose = np.eye(4)
    pose[:3, 3] = [0.03, 0.0, 0.0]
    scans = rangefuse.ScanSet.from_arrays([
        {"points": a, "name": "left", "confidence": np.ones((60, 80))},
        {"points": b, "pose": pose},
    ])
    assert len(scans) == 2 and scans[0].name == "left" and scans[1].name == "scan1"
    assert scans[0].path is None
    # The raster is kept; the 40 non-finite cells are its holes.
    assert scans[0].grid_shape == (60, 80)
    assert len(scans[0]) == 60 * 80 - 40 and scans[0].dropped_nonfinite == 40
    grid = scans[0].grid
    assert grid is not None and int((grid < 0).sum()) == 40
    # Placed by the pose, in world coordinates.
    w0, w1 = scans[0].world_points(), scans[1].world_points()
    assert np.allclose(w1 - w0, [0.03, 0.0, 0.0], atol=1e-6)
    assert np.allclose(scans[1].transform, pose)
    assert scans[0].confidence is not None and np.all(scans[0].confidence == 1.0)
    # Normals estimated from the raster, facing the scanner (the frame's zero, -z side).
    n = scans[0].normals
    assert n is not None and float(np.median(n[:, 2])) < -0.9
    mesh = rangefuse.reconstruct(scans)
    assert len(mesh) > 1000
    # The same samples as a loaded range map give the same points.
    loaded = rangefuse.load(bunny_conf.parent / "bun000.ply")
    again = rangefuse.ScanSet.from_arrays([{"points": loaded[0].world_points()}], normals=False)
    assert np.array_equal(again[0].world_points(), loaded[0].world_points())
    with pytest.raises(ValueError, match="no file to name"):
        again.save_alignment(Path("never.aln"))


def test_from_arrays_refuses_bad_input_naming_the_scan_and_key() -> None:
    ok = np.zeros((10, 3))
    ok[:, 0] = np.arange(10)
    cases = [
        ({"points": np.zeros((10, 2))}, rangefuse.ParameterError, r"scan 0: points have shape \[10, 2\]"),
        ({"points": ok, "colour": ok}, rangefuse.ParameterError, "scan 0: unknown key 'colour'"),
        ({"points": ok, "normals": np.zeros((9, 3))}, rangefuse.ParameterError, "scan 0: normals have shape"),
        ({"points": ok, "confidence": np.ones(3)}, rangefuse.ParameterError, "scan 0: confidence has shape"),
        ({"points": ok, "pose": np.eye(3)}, rangefuse.ParameterError, r"scan 0: pose has shape \[3, 3\]"),
        ({"points": ok, "pose": np.diag([1.0, 1.0, 0.0, 1.0])}, rangefuse.TransformError, "scan0"),
        ({"points": np.full((4, 3), np.nan)}, rangefuse.EmptyScanError, "scan0"),
        ({"points": "not numbers"}, rangefuse.ParameterError, "scan 0: points must be an array of numbers"),
        ("not a dict", rangefuse.ParameterError, "scan 0: expected a dict"),
    ]
    for scan, error, message in cases:
        with pytest.raises(error, match=message):
            rangefuse.ScanSet.from_arrays([scan], normals=False)
    with pytest.raises(rangefuse.UnsupportedInputError):
        rangefuse.ScanSet.from_arrays([])
