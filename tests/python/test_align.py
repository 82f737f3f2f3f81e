"""rangefuse.align: registration refinement of a misaligned virtual campaign."""

from pathlib import Path

import numpy as np
import pytest

import rangefuse
from spheres import uv_sphere


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("align") / "scan"
    rangefuse.simulate(uv_sphere(60, 120, bump=0.1), out, views=6, width=240, height=180, rotation=0.4, translation=0.01, noise=5e-4, seed=4)
    return out


def test_align_returns_a_refined_copy_and_its_report(campaign: Path) -> None:
    scans = rangefuse.load(campaign / "scans.conf")
    refined, report = rangefuse.align(scans, return_report=True)
    assert isinstance(refined, rangefuse.ScanSet) and len(refined) == len(scans) == 6
    before, after = report["residual_before"]["median"], report["residual_after"]["median"]
    assert after < 0.2 * before, (before, after)
    assert report["scans"][0]["held"] == "the fixed range map"
    assert all(p["status"] == "used" for p in report["pairs"])
    # The fixed range map keeps its pose; the others move, and the input is untouched.
    assert np.array_equal(refined[0].transform, scans[0].transform)
    moved = [not np.allclose(refined[k].transform, scans[k].transform, atol=1e-9) for k in range(1, 6)]
    assert all(moved)
    assert np.array_equal(rangefuse.load(campaign / "scans.conf")[3].points, scans[3].points)
    # Closer to the true poses (written by simulate) than the misaligned ones.
    truth = rangefuse.load(campaign / "true_poses.conf")
    err = lambda s: max(float(np.abs(s[k].transform[:3, 3] - truth[k].transform[:3, 3]).max()) for k in range(6))  # noqa: E731
    assert err(refined) < 0.3 * err(scans), (err(refined), err(scans))
    # Plain call: the ScanSet only; same poses for any thread count.
    one = rangefuse.align(scans, threads=1)
    two = rangefuse.align(scans, threads=2)
    assert all(np.array_equal(one[k].transform, two[k].transform) for k in range(6))
    assert all(np.array_equal(one[k].transform, refined[k].transform) for k in range(6))


def test_align_refuses_bad_input(campaign: Path) -> None:
    scans = rangefuse.load(campaign / "scans.conf")
    with pytest.raises(rangefuse.ParameterError, match="parameter rounds = 0"):
        rangefuse.align(scans, align_rounds=0)
    with pytest.raises(rangefuse.ParameterError, match="fixed range map 9 does not exist"):
        rangefuse.align(scans, fixed=9)
    with pytest.raises(rangefuse.ParameterError, match="max_motion"):
        rangefuse.align(scans, max_motion=float("nan"))
    one = rangefuse.load(campaign / "scan_000.ply")
    with pytest.raises(rangefuse.UnsupportedInputError, match="at least two range maps"):
        rangefuse.align(one)


def test_reconstruct_checks_the_registration_by_default(campaign: Path) -> None:
    scans = rangefuse.load(campaign / "scans.conf")
    mesh, report = rangefuse.reconstruct(scans, return_report=True)
    reg = report["registration"]
    assert reg["mode"] == "auto"
    check = reg["check"]
    assert check["needed"] is True and check["threshold"] == 2.0
    assert "refining the registration" in check["reason"]
    assert max(s["ratio"] for s in check["scans"]) >= 2.0
    assert reg["refined"]["residual_after"]["median"] < 0.2 * reg["refined"]["residual_before"]["median"]
    # auto refining gives the mesh of align="on"; the scanset is not moved.
    on = rangefuse.reconstruct(scans, align="on")
    assert np.array_equal(on.vertices, mesh.vertices) and np.array_equal(on.faces, mesh.faces)
    assert np.array_equal(rangefuse.load(campaign / "scans.conf")[3].points, scans[3].points)
    off, report = rangefuse.reconstruct(scans, align="off", return_report=True)
    assert report["registration"] == {"mode": "off", "check": None, "refined": None, "dropped": []}
    assert not np.array_equal(off.vertices.shape, mesh.vertices.shape) or not np.array_equal(off.vertices, mesh.vertices)
    # At the true poses the check keeps them, and the mesh is that of align="off".
    truth = rangefuse.load(campaign / "true_poses.conf")
    kept, report = rangefuse.reconstruct(truth, return_report=True)
    assert report["registration"]["check"]["needed"] is False
    assert report["registration"]["refined"] is None
    plain = rangefuse.reconstruct(truth, align="off")
    assert np.array_equal(kept.vertices, plain.vertices) and np.array_equal(kept.faces, plain.faces)
    with pytest.raises(rangefuse.ParameterError, match="align"):
        rangefuse.reconstruct(truth, align="yes")


def test_save_alignment_writes_poses_that_reload_where_they_are(campaign: Path, tmp_path: Path) -> None:
    scans = rangefuse.load(campaign / "scans.conf")
    refined = rangefuse.align(scans)
    for name in ["refined.aln", "refined.conf"]:
        out = campaign.parent / name  # beside the scans: names relative to it
        refined.save_alignment(out)
        text = out.read_text()
        assert "scan/scan_001.ply" in text, text
        back = rangefuse.load(out)
        assert len(back) == 6
        for k in range(6):
            assert np.allclose(back[k].transform, refined[k].transform, atol=1e-9), (name, k)
            assert np.allclose(back[k].world_points(), refined[k].world_points(), atol=1e-6)
    with pytest.raises(ValueError, match=r"x\.txt: .*must end in \.aln or \.conf"):
        refined.save_alignment(tmp_path / "x.txt")
    assert not (tmp_path / "x.txt").exists()
    with pytest.raises(OSError, match="cannot write"):
        refined.save_alignment(tmp_path / "no" / "such" / "x.aln")
