"""The misalignment measure, perturb and the adaptive support from Python."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rangefuse

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "data" / "bunny" / "bun.conf"
SCANS = [REPO / "data" / "bunny" / "bun000.ply", REPO / "data" / "bunny" / "bun045.ply"]


@pytest.fixture(scope="module")
def two_scans() -> rangefuse.ScanSet:
    return rangefuse.load(SCANS)


def test_perturb_moves_each_range_map_by_the_asked_motion(two_scans: rangefuse.ScanSet) -> None:
    moved = rangefuse.perturb(two_scans, rotation=0.5, translation=0.001, seed=3)
    assert len(moved) == 2
    for a, b in zip(two_scans, moved):
        pa, pb = a.world_points(), b.world_points()
        assert pa.shape == pb.shape
        # The centroid moves by the translation (rotation is about the centroid).
        shift = np.linalg.norm(pb.mean(0) - pa.mean(0))
        assert abs(shift - 0.001) < 1e-5, shift
        # The pose includes the motion: its rotation differs from the original by 0.5 degrees.
        r = b.transform[:3, :3] @ a.transform[:3, :3].T
        angle = np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))
        assert abs(angle - 0.5) < 1e-3, angle
    again = rangefuse.perturb(two_scans, rotation=0.5, translation=0.001, seed=3)
    assert np.array_equal(again[1].points, moved[1].points)
    other = rangefuse.perturb(two_scans, rotation=0.5, translation=0.001, seed=4)
    assert not np.array_equal(other[1].points, moved[1].points)
    with pytest.raises(rangefuse.ParameterError, match="rotation"):
        rangefuse.perturb(two_scans, rotation=float("nan"), translation=0.0)


def test_perturb_keep_first_leaves_the_reference_where_it_is(two_scans: rangefuse.ScanSet, tmp_path: Path) -> None:
    kept = rangefuse.perturb(two_scans, rotation=0.5, translation=0.001, seed=3, keep_first=True)
    moved = rangefuse.perturb(two_scans, rotation=0.5, translation=0.001, seed=3)
    assert np.array_equal(kept[0].transform, two_scans[0].transform)
    assert np.array_equal(kept[0].points, two_scans[0].points)
    assert not np.array_equal(moved[0].points, two_scans[0].points)
    # The others move as without it, and as `rangefuse perturb --keep-first` writes them.
    assert np.array_equal(kept[1].transform, moved[1].transform)
    out = tmp_path / "p.conf"
    argv = ["rangefuse", "-q", "perturb", *map(str, SCANS), "-o", str(out), "--rotation", "0.5",
            "--translation", "0.001", "--seed", "3", "--keep-first"]
    assert rangefuse._rangefuse._run_cli(argv) == 0
    cli = rangefuse.load(out)
    for a, b in zip(cli, kept):
        assert np.allclose(a.transform, b.transform, atol=1e-9)


def test_misalignment_grows_with_the_perturbation(two_scans: rangefuse.ScanSet) -> None:
    bunny = rangefuse.load(DEMO)
    ws = rangefuse.compute_weights(bunny, misalign_seed=1)
    base = np.concatenate([w["misalignment"] for w in ws])
    assert base.shape == (sum(len(r) for r in bunny),) and base.dtype == np.float32
    assert np.all(np.isfinite(base)) and np.all(base >= 0)
    moved = rangefuse.perturb(bunny, rotation=0.0, translation=0.0005, seed=2)
    mw = rangefuse.compute_weights(moved, misalign_seed=1)
    shifted = np.concatenate([w["misalignment"] for w in mw])
    print(f"median misalignment {np.median(base):.6f} -> {np.median(shifted):.6f} after 0.5 mm shifts")
    # Registered: about the scanner noise (0.13 mm); each scan moved by 0.5 mm: sheets
    # disagree by up to 1 mm and the measure is about half that.
    assert np.median(base) < 0.0002
    assert np.median(shifted) > 2.0 * np.median(base)
    without = rangefuse.compute_weights(two_scans, misalignment=False)
    assert "misalignment" not in without[0]
    with pytest.raises(rangefuse.ParameterError, match="misalign_fraction"):
        rangefuse.compute_weights(two_scans, misalign_fraction=0.0)


def test_reconstruct_adaptive(two_scans: rangefuse.ScanSet) -> None:
    mesh = rangefuse.reconstruct(two_scans, voxel=0.001, adaptive=True)
    assert len(mesh) > 5000 and np.all(np.isfinite(mesh.vertices))
    with pytest.raises(rangefuse.ParameterError, match="kappa"):
        rangefuse.reconstruct(two_scans, voxel=0.001, adaptive=True, kappa=-2.0)
    with pytest.raises(rangefuse.ParameterError, match="adaptive=True"):
        rangefuse.reconstruct(two_scans, kappa=3.0)
