"""rangefuse.load on small files written by the tests (io/load.rs)."""

from __future__ import annotations

import concurrent.futures
from pathlib import Path

import numpy as np
import pytest

import rangefuse
from rangefuse import RangefuseWarning


def test_ascii_ply(tmp_path, ply, plane_points):
    pts = plane_points(5)
    s = rangefuse.load(str(ply(tmp_path / "flat.ply", pts)))
    assert len(s) == 1 and s.num_samples == 25
    rm = s[0]
    assert rm.name == "flat"
    assert rm.path == str(tmp_path / "flat.ply")
    np.testing.assert_array_equal(rm.points, np.array(pts, dtype=np.float32))
    assert s.origin == (0.0, 0.0, 0.0)
    assert s.warnings == []
    # No grid, no faces: PCA normals, unit length, perpendicular to the plane.
    assert rm.normal_source in ("pca+propagation", "pca+viewpoint")
    np.testing.assert_allclose(np.abs(rm.normals[:, 2]), 1.0, atol=1e-5)


def test_pathlike_and_list_of_mixed_kinds(tmp_path, ply, plane_points):
    a = ply(tmp_path / "a.ply", plane_points(4), binary=True)
    b = ply(tmp_path / "b.ply", plane_points(3, z=1.0))
    (tmp_path / "sub").mkdir()
    c = ply(tmp_path / "sub" / "c.ply", plane_points(2))
    conf = tmp_path / "sub" / "scans.conf"
    conf.write_text("camera 0 0 0 0 0 0 1\nbmesh c.ply 1 2 3 0 0 0 1\n")
    s = rangefuse.load([a, str(b), conf])
    assert [rm.name for rm in s] == ["a", "b", "c"]
    assert [len(rm) for rm in s] == [16, 9, 4]
    assert s.num_samples == 29
    np.testing.assert_allclose(s[2].world_points()[0], [1, 2, 3])
    np.testing.assert_allclose(s[2].transform[:3, 3], [1, 2, 3])
    assert s[2].path == str(c)
    # A tuple works as well as a list.
    assert rangefuse.load((a, b)).num_samples == 25


def test_xf_sibling_places_a_ply(tmp_path, ply, plane_points):
    p = ply(tmp_path / "moved.ply", plane_points(3))
    (tmp_path / "moved.xf").write_text("1 0 0 10\n0 1 0 0\n0 0 1 0\n0 0 0 1\n")
    rm = rangefuse.load(p)[0]
    np.testing.assert_allclose(rm.world_points()[:, 0], np.array(plane_points(3))[:, 0] + 10)


def test_nan_samples_are_dropped_with_a_warning(tmp_path, ply, plane_points):
    pts = plane_points(4)
    pts[3] = [float("nan"), 0.0, 0.0]
    pts[7] = [0.0, float("inf"), 0.0]
    p = ply(tmp_path / "holes.ply", pts)
    with pytest.warns(RangefuseWarning, match="holes.ply: dropped 2 samples") as rec:
        s = rangefuse.load(p)
    rm = s[0]
    assert rm.dropped_nonfinite == 2
    assert len(rm) == 14 and rm.points.shape == (14, 3)
    assert np.isfinite(rm.points).all()
    assert any("dropped 2 samples" in w for w in s.warnings)
    assert len(rec) == len(s.warnings)
    # The warning points at the caller, not at rangefuse internals.
    assert rec[0].filename == __file__


def test_far_away_data_keeps_sub_millimetre_precision(tmp_path, ply):
    # A 20 x 20 patch sampled every 0.1 mm, a million metres from zero, stored in f64:
    # float32 alone has a 6 cm step there.
    step = 1e-4
    world = np.array(
        [[1.0e6 + c * step, 2.0e6 - r * step, 1.0e6 + 0.5 * c * step]
         for r in range(20) for c in range(20)],
        dtype=np.float64,
    )
    p = ply(tmp_path / "survey.ply", world.tolist(), double=True)
    s = rangefuse.load(p)
    assert s.origin != (0.0, 0.0, 0.0)
    rm = s[0]
    assert np.abs(rm.points).max() < 1.0  # stored relative to the origin
    back = rm.world_points()
    assert back.dtype == np.float64
    assert np.abs(back - world).max() < 1e-6  # a micrometre
    np.testing.assert_allclose(np.diff(back[:20, 0]), step, atol=1e-7)
    b = s.bounds
    np.testing.assert_allclose(b[0], world.min(axis=0), atol=1e-6)
    np.testing.assert_allclose(b[1], world.max(axis=0), atol=1e-6)
    # Normals were estimated in the stored frame and are unit length.
    np.testing.assert_allclose(np.linalg.norm(rm.normals, axis=1), 1.0, atol=1e-5)


def test_explicit_origin(tmp_path, ply, plane_points):
    p = ply(tmp_path / "a.ply", plane_points(3))
    s = rangefuse.load(p, origin=[1.0, 2.0, 3.0])
    assert s.origin == (1.0, 2.0, 3.0)
    np.testing.assert_allclose(s[0].points, np.array(plane_points(3)) - [1, 2, 3], atol=1e-6)
    np.testing.assert_allclose(s[0].world_points(), plane_points(3), atol=1e-6)


def test_normals_false_keeps_only_file_normals(tmp_path, ply, plane_points):
    bare = ply(tmp_path / "bare.ply", plane_points(3))
    rm = rangefuse.load(bare, normals=False)[0]
    assert rm.normals is None and rm.normal_source == "none"
    n = [[0.0, 0.0, 2.0]] * 9  # not unit: normalised at load time
    with_n = ply(tmp_path / "with_n.ply", plane_points(3), normals=n)
    rm = rangefuse.load(with_n, normals=False)[0]
    assert rm.normal_source == "file"
    np.testing.assert_allclose(rm.normals, [[0, 0, 1]] * 9)


def test_results_do_not_depend_on_threads(tmp_path, ply, plane_points):
    paths = [ply(tmp_path / f"s{i}.ply", plane_points(6, z=0.1 * i)) for i in range(4)]
    one = rangefuse.load(paths, threads=1)
    two = rangefuse.load(paths, threads=2)
    every = rangefuse.load(paths, threads=0)
    for a, b, c in zip(one, two, every):
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.normals, b.normals)
        np.testing.assert_array_equal(a.normals, c.normals)


def test_concurrent_loads_from_python_threads(tmp_path, ply, plane_points):
    p = ply(tmp_path / "a.ply", plane_points(8))
    with concurrent.futures.ThreadPoolExecutor(4) as ex:
        sets = list(ex.map(lambda _: rangefuse.load(p), range(8)))
    for s in sets:
        np.testing.assert_array_equal(s[0].points, sets[0][0].points)


def test_accepts_any_pathlike(tmp_path, ply, plane_points):
    p = ply(tmp_path / "a.ply", plane_points(2))

    class Custom:
        def __fspath__(self) -> str:
            return str(p)

    assert rangefuse.load(Custom()).num_samples == 4
    assert rangefuse.load(Path(p)).num_samples == 4


def test_info_is_what_the_command_prints(bunny_conf) -> None:
    import subprocess
    import sysconfig
    from pathlib import Path

    scans = rangefuse.load(bunny_conf)
    d = rangefuse.info(scans)
    assert len(d["range_maps"]) == 10 and d["samples"] == scans.num_samples
    first = d["range_maps"][0]
    assert first["name"] == "bun000" and first["samples"] == len(scans[0])
    assert first["grid"]["width"] == 512 and first["grid"]["height"] == 400
    assert first["normals"].startswith("none in file") and first["confidence"] is False
    assert first["transform"] == scans[0].transform.tolist()
    assert 0.0004 < d["spacing"] < 0.0008 and d["diagonal"] > 0.1
    assert rangefuse.info(scans, spacing=False)["range_maps"][0]["spacing"] is None
    # The command prints the same figures.
    exe = Path(sysconfig.get_path("scripts")) / "rangefuse"
    out = subprocess.run([str(exe), "info", str(bunny_conf), "-q"], capture_output=True, text=True, check=True).stdout
    assert f"  spacing     {first['spacing']:.6f} (median nearest-neighbour distance)" in out
    assert f"  spacing     {d['spacing']:.6f} (median over range maps)" in out
