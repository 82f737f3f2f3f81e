"""rangefuse.simulate and rangefuse.compare: the virtual range scanner and surface metrics."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import rangefuse
from spheres import uv_sphere


SMALL = dict(width=64, height=48, seed=2)


def test_simulated_samples_lie_on_the_sphere_and_the_json_matches(tmp_path: Path) -> None:
    v, f = uv_sphere()
    out = tmp_path / "c"
    info = rangefuse.simulate((v, f), out, views=4, noise=0.0, rotation=0.5, translation=0.01, **SMALL)
    assert info["folder"] == str(out)
    with open(out / "simulation.json") as fh:
        on_disk = json.load(fh)
    assert {k: x for k, x in info.items() if k != "folder"} == on_disk
    views = info["views"]
    assert len(views) == 4 == len(list(out.glob("scan_*.ply")))
    assert info["parameters"]["noise"] == 0.0 and info["parameters"]["seed"] == 2
    # The true poses put every sample on the mesh: within the faces' sag of the sphere.
    true = rangefuse.load(out / "true_poses.conf")
    assert len(true) == 4
    r = np.linalg.norm(np.vstack([rm.world_points() for rm in true]), axis=1)
    assert r.size == sum(x["counts"]["samples"] for x in views) == info["samples"]
    # The deepest point of a face: the middle of a quad diagonal, half of (pi / 48) sqrt 2
    # away from its corners.
    sag = 1.0 - np.cos(np.pi / 48 / np.sqrt(2))
    assert r.max() < 1.0 + 1e-6 and r.min() > 1.0 - 1.5 * sag
    # The registered poses are in scans.conf, misaligned but for the first (the anchor).
    reg = rangefuse.load(out / "scans.conf")
    for rm, t, x in zip(reg, true, views):
        assert rm.grid_shape == (x["height"], x["width"])
        assert np.allclose(rm.transform, np.array(x["registered_pose"]).reshape(4, 4), atol=1e-12)
        assert np.allclose(t.transform, np.array(x["true_pose"]).reshape(4, 4), atol=1e-12)
        m = np.array(x["misalignment"]["matrix"]).reshape(4, 4)
        moved = t.world_points() @ m[:3, :3].T + m[:3, 3]
        assert np.abs(moved - rm.world_points()).max() < 1e-6
    assert views[0]["misalignment"]["rotation_degrees"] == 0.0
    assert all(x["misalignment"]["rotation_degrees"] != 0.0 for x in views[1:])
    truth = out / "truth.ply"
    assert truth.is_file() and not list(out.glob(".*"))


def test_same_seed_same_samples_and_options_are_applied(tmp_path: Path) -> None:
    v, f = uv_sphere(24, 48)
    a = rangefuse.simulate((v, f), tmp_path / "a", views=3, outliers=0.02, resolution_spread=0.25, **SMALL)
    b = rangefuse.simulate((v, f), tmp_path / "b", views=3, outliers=0.02, resolution_spread=0.25, threads=1, **SMALL)
    c = rangefuse.simulate((v, f), tmp_path / "c", views=3, outliers=0.02, resolution_spread=0.25, width=64, height=48, seed=3)
    pa = rangefuse.load(tmp_path / "a" / "scans.conf")
    pb = rangefuse.load(tmp_path / "b" / "scans.conf")
    pc = rangefuse.load(tmp_path / "c" / "scans.conf")
    for x, y in zip(pa, pb):
        assert np.array_equal(x.points, y.points)
    assert not np.array_equal(pa[1].points, pc[1].points)
    assert a["views"] == b["views"] and a["views"] != c["views"]
    assert len({(x["width"], x["height"]) for x in a["views"]}) > 1
    assert sum(x["counts"]["outliers"] for x in a["views"]) > 0
    # A turntable with z up, and explicit viewpoints.
    t = rangefuse.simulate((v, f), tmp_path / "t", layout="turntable", views=5, top=2, up="z", **SMALL)
    assert t["parameters"]["layout"] == {"kind": "turntable", "elevation": 15.0, "top": 2, "top_elevation": 60.0}
    g = rangefuse.simulate((v, f), tmp_path / "g", viewpoints=[[0, 0, 4], [4, 0, 0, 0, 0, 0, 0, 0, 1]], **SMALL)
    assert [x["position"] for x in g["views"]] == [[0.0, 0.0, 4.0], [4.0, 0.0, 0.0]]
    assert g["views"][1]["up"] == [0.0, 0.0, 1.0]


def test_simulate_errors_are_specific(tmp_path: Path) -> None:
    v, f = uv_sphere(8, 16)
    out = tmp_path / "o"
    with pytest.raises(rangefuse.ParameterError, match="parameter noise = -1"):
        rangefuse.simulate((v, f), out, noise=-1.0)
    with pytest.raises(rangefuse.ParameterError, match="layout"):
        rangefuse.simulate((v, f), out, layout="cube")  # type: ignore[arg-type]
    with pytest.raises(rangefuse.ParameterError, match="viewpoints"):
        rangefuse.simulate((v, f), out, viewpoints=[[0, 0]])
    with pytest.raises(rangefuse.ParameterError, match="up"):
        rangefuse.simulate((v, f), out, up="w")
    with pytest.raises(rangefuse.ParameterError, match="face 0: vertex index 999"):
        rangefuse.simulate((v, np.array([[0, 1, 999]])), out)
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 x\n3 0 1 2\n")
    with pytest.raises(rangefuse.FormatError, match=r"bad.off: line 5: vertex 2: 'x' is not a finite number"):
        rangefuse.simulate(bad, out)
    with pytest.raises(rangefuse.ScanNotFoundError):
        rangefuse.simulate(tmp_path / "none.obj", out)
    with pytest.raises(rangefuse.UnsupportedInputError, match="expected .ply, .off or .obj"):
        rangefuse.simulate(tmp_path / "m.stl", out)
    views = tmp_path / "v.txt"
    views.write_text("0 0 5\n1 2\n")
    with pytest.raises(rangefuse.FormatError, match="v.txt: line 2"):
        rangefuse.simulate((v, f), out, viewpoints=views)
    # Looking away from the mesh: nothing to see.
    with pytest.raises(rangefuse.SimulationError, match="view 0 at"):
        rangefuse.simulate((v, f), out, viewpoints=[[0, 0, 5, 0, 0, 10]], **SMALL)
    with pytest.raises(TypeError, match="mesh: expected a path"):
        rangefuse.simulate(42, out)  # type: ignore[arg-type]
    assert not out.exists()


def test_compare_self_scaled_and_reconstructed(tmp_path: Path) -> None:
    v, f = uv_sphere(48, 96)
    same = rangefuse.compare((v, f), (v, f), samples=20_000)
    for side in ("accuracy", "completeness"):
        for stat in ("mean", "median", "p95", "max"):
            assert same[side][stat] < 1e-12
    assert same["chamfer"] < 1e-12 and same["fscore"]["fscore"] == 1.0
    assert abs(same["normal_consistency"] - 1.0) < 1e-12
    topo = same["topology"]
    assert (topo["vertices"], topo["faces"]) == (len(v), len(f))
    assert (topo["boundary_loops"], topo["non_manifold_edges"], topo["components"], topo["euler_characteristic"]) == (0, 0, 1, 2)
    assert topo["watertight"] is True
    # A sphere larger by e: every statistic is e, the F-score switches at e.
    e = 0.01
    big = rangefuse.compare((v, f), (v * (1 + e), f), samples=50_000, threshold=0.5 * e)
    for side in ("accuracy", "completeness"):
        for stat in ("mean", "median", "p95", "max"):
            assert abs(big[side][stat] - e) < 0.01 * e, (side, stat, big[side][stat])
        assert abs(big[side]["relative"]["mean"] - big[side]["mean"] / big["reference_diagonal"]) < 1e-15
    assert big["fscore"]["fscore"] == 0.0
    assert rangefuse.compare((v, f), (v * (1 + e), f), samples=5000, threshold=2 * e)["fscore"]["fscore"] == 1.0
    # The error map: every vertex of the larger sphere lies e above a vertex of the
    # smaller, inscribed polyhedron, whose nearest point it is.
    report, d = rangefuse.compare((v * (1 + e), f), (v, f), samples=1000, return_distances=True)
    assert d.dtype == np.float64 and d.shape == (len(v),)
    assert report["topology"]["vertices"] == len(v)
    assert float(np.abs(d - e).max()) < 1e-9, float(np.abs(d - e).max())
    with_vertices = rangefuse.compare((v, f), (v, f), samples=1000, vertices=True)
    assert with_vertices["accuracy"]["count"] == 1000 + len(v) and with_vertices["vertices"] is True
    assert same["accuracy"]["count"] == 20_000 and same["vertices"] is False
    # A simulated campaign, reconstructed, against its truth (a Mesh and a path).
    out = tmp_path / "c"
    rangefuse.simulate((v * 0.1, f), out, views=6, width=120, height=90)
    mesh = rangefuse.reconstruct(rangefuse.load(out / "scans.conf"))
    r = rangefuse.compare(mesh, out / "truth.ply", samples=20_000)
    assert r["fscore"]["fscore"] > 0.99
    assert r["relative"]["chamfer"] < 5e-4
    assert r["normal_consistency"] > 0.99
    assert r["topology"]["non_manifold_edges"] == 0
    assert r["topology"]["non_manifold_vertices"] == 0


def test_compare_errors_are_specific(tmp_path: Path) -> None:
    v, f = uv_sphere(8, 16)
    with pytest.raises(rangefuse.ParameterError, match="parameter threshold = -1"):
        rangefuse.compare((v, f), (v, f), threshold=-1.0)
    with pytest.raises(rangefuse.ParameterError, match="reference: faces have shape"):
        rangefuse.compare((v, f), (v, f[:, :2]))
    with pytest.raises(rangefuse.SimulationError, match="reference has no triangles"):
        rangefuse.compare((v, f), (v, np.zeros((0, 3), dtype=np.int64)))
    with pytest.raises(rangefuse.ScanNotFoundError):
        rangefuse.compare((v, f), tmp_path / "none.ply")
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    with pytest.raises(rangefuse.FormatError, match="bad.obj: line 4: face: vertex index 4 out of range"):
        rangefuse.compare(bad, (v, f))
    with pytest.raises(rangefuse.ParameterError, match="mesh: vertex 0: coordinate is NaN"):
        w = v.copy()
        w[f[0][0]] = np.nan
        rangefuse.compare((w, f), (v, f))


def test_anchor_false_misaligns_the_first_view_too(tmp_path: Path) -> None:
    v, f = uv_sphere(16, 32)
    poses = {}
    for anchor in (True, False):
        out = tmp_path / str(anchor)
        rangefuse.simulate((v, f), out, views=3, anchor=anchor, rotation=0.5, **SMALL)
        registered, true = rangefuse.load(out / "scans.conf"), rangefuse.load(out / "true_poses.conf")
        poses[anchor] = np.allclose(registered[0].transform, true[0].transform, atol=1e-12)
    # The anchor keeps its true pose; without it, the first view moves like the others.
    assert poses == {True: True, False: False}


def test_compare_rigid_and_distance_map(tmp_path: Path) -> None:
    plyfile = pytest.importorskip("plyfile")
    v, f = uv_sphere(24, 48, bump=0.1)
    moved = v + [0.01, -0.005, 0.0]
    plain = rangefuse.compare((moved, f), (v, f), samples=20000)
    rigid = rangefuse.compare((moved, f), (v, f), samples=20000, rigid=True)
    # The fit undoes the shift: the scores of the moved-back mesh, and the motion.
    assert "rigid_fit" not in plain
    assert rigid["rigid_fit"]["translation_length"] == pytest.approx(np.hypot(0.01, 0.005), rel=0.05)
    assert rigid["accuracy"]["mean"] < 0.1 * plain["accuracy"]["mean"]
    # distances= writes the error map of `--distances`, the same bytes as the command.
    mesh_off, ref_off = tmp_path / "m.off", tmp_path / "r.off"
    for path, verts in ((mesh_off, moved), (ref_off, v)):
        lines = ["OFF", f"{len(verts)} {len(f)} 0"]
        lines += [" ".join(repr(float(c)) for c in p) for p in verts]
        lines += ["3 " + " ".join(str(int(i)) for i in t) for t in f]
        path.write_text("\n".join(lines) + "\n")
    for ascii in (False, True):
        out = tmp_path / f"d{ascii}.ply"
        report, d = rangefuse.compare(mesh_off, ref_off, samples=20000, distances=out, ascii=ascii,
                                      return_distances=True)
        assert out.read_bytes().startswith(b"ply\nformat " + (b"ascii" if ascii else b"binary_little_endian"))
        ply = plyfile.PlyData.read(str(out))["vertex"]
        assert np.allclose(np.asarray(ply["distance"]), d, atol=1e-7)
        cli = tmp_path / f"cli{ascii}.ply"
        flags = ["--ascii"] if ascii else []
        assert rangefuse._rangefuse._run_cli(["rangefuse", "-q", "compare", str(mesh_off), str(ref_off), "--samples",
                                              "20000", "--distances", str(cli), *flags]) == 0
        assert cli.read_bytes() == out.read_bytes()
    with pytest.raises(rangefuse.ParameterError, match="ascii needs distances"):
        rangefuse.compare((moved, f), (v, f), ascii=True)
    with pytest.raises(rangefuse.UnsupportedOutputError):
        rangefuse.compare((moved, f), (v, f), distances=tmp_path / "d.xyz")
