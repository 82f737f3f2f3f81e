"""Scanner colour through to the mesh (mls/vertex_colors.rs): a coloured E57 written by
pye57 and a coloured PTX, loaded, merged, written in every coloured format and read
back by trimesh; colours and intensities given as numpy arrays; the renderer's
picture of a coloured mesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pye57
import pytest
import trimesh

import rangefuse

ROWS, COLS = 40, 60
SPACING = 0.01


def _grid() -> np.ndarray:
    """(ROWS, COLS, 3) samples of the plane z = -1 seen by a scanner at the origin."""
    x = (np.arange(COLS) - (COLS - 1) / 2) * SPACING
    y = (np.arange(ROWS) - (ROWS - 1) / 2) * SPACING
    xx, yy = np.meshgrid(x, y)
    return np.stack([xx, yy, np.full_like(xx, -1.0)], axis=-1)


def _gradient(points: np.ndarray) -> np.ndarray:
    """A colour linear in x: red rising from 0 to 255 across the scan, green 100,
    blue falling; uint8, shaped as the points."""
    x = points[..., 0]
    t = (x - x.min()) / (x.max() - x.min())
    r = np.round(255 * t)
    return np.stack([r, np.full_like(r, 100), 255 - r], axis=-1).astype(np.uint8)


def _expected(vertices: np.ndarray) -> np.ndarray:
    half = (COLS - 1) / 2 * SPACING
    t = (vertices[:, 0] + half) / (2 * half)
    return np.stack([255 * t, np.full_like(t, 100), 255 - 255 * t], axis=-1)


def _check_gradient(mesh: rangefuse.Mesh) -> None:
    """Away from the border (where the kernel sees one side only), the blend of a
    linear colour is that colour, up to the rounding to 8 bits (measured: 0.49)."""
    assert mesh.colors is not None
    assert mesh.colors.shape == (len(mesh.vertices), 3) and mesh.colors.dtype == np.uint8
    v = mesh.vertices
    inner = (np.abs(v[:, 0]) < 0.2) & (np.abs(v[:, 1]) < 0.12)
    assert inner.sum() > 500
    err = np.abs(mesh.colors[inner].astype(float) - _expected(v[inner]))
    assert err.max() <= 0.5 + 1e-6, err.max()


def _write_e57(path: Path) -> np.ndarray:
    points = _grid()
    colors = _gradient(points)
    rows, cols = np.meshgrid(np.arange(ROWS), np.arange(COLS), indexing="ij")
    data = {
        "cartesianX": points[..., 0].ravel(),
        "cartesianY": points[..., 1].ravel(),
        "cartesianZ": points[..., 2].ravel(),
        "colorRed": colors[..., 0].ravel().astype(np.uint8),
        "colorGreen": colors[..., 1].ravel().astype(np.uint8),
        "colorBlue": colors[..., 2].ravel().astype(np.uint8),
        "rowIndex": rows.ravel().astype(np.int32),
        "columnIndex": cols.ravel().astype(np.int32),
    }
    with pye57.E57(str(path), mode="w") as e57:
        e57.write_scan_raw(data, name="plane")
    return colors


def test_a_coloured_e57_written_by_pye57_comes_through_to_the_mesh(tmp_path: Path) -> None:
    colors = _write_e57(tmp_path / "plane.e57")
    scans = rangefuse.load(tmp_path / "plane.e57")
    (rm,) = scans
    assert rm.colors is not None
    # pye57 writes the points in row order; every colour arrives exactly.
    assert sorted(map(tuple, rm.colors.tolist())) == sorted(
        map(tuple, colors.reshape(-1, 3).tolist())
    )
    mesh, report = rangefuse.reconstruct(scans, align="off", return_report=True)
    _check_gradient(mesh)
    assert report["color"]["source"] == "rgb"
    assert report["color"]["range_maps"] == 1
    assert report["color"]["uncoloured_vertices"] == 0
    # No colour asked for: none.
    assert rangefuse.reconstruct(scans, align="off", color="none").colors is None


def _write_ptx(path: Path) -> None:
    """A PTX scan of the plane with `x y z intensity r g b` lines, column by column
    (the format's order), identity pose."""
    points = _grid()
    colors = _gradient(points)
    lines = [str(COLS), str(ROWS), "0 0 0", "1 0 0", "0 1 0", "0 0 1"]
    lines += ["1 0 0 0", "0 1 0 0", "0 0 1 0", "0 0 0 1"]
    for c in range(COLS):
        for r in range(ROWS):
            p, k = points[r, c], colors[r, c]
            lines.append(f"{p[0]:.6f} {p[1]:.6f} {p[2]:.6f} 0.5 {k[0]} {k[1]} {k[2]}")
    path.write_text("\n".join(lines) + "\n")


def test_a_coloured_ptx_comes_through_to_every_coloured_format(tmp_path: Path) -> None:
    _write_ptx(tmp_path / "plane.ptx")
    scans = rangefuse.load(tmp_path / "plane.ptx")
    assert scans[0].colors is not None and len(scans[0].colors) == ROWS * COLS
    mesh = rangefuse.reconstruct(scans, align="off")
    _check_gradient(mesh)
    # PLY (binary and ASCII) and GLB (COLOR_0) keep 8-bit colours exactly; OBJ writes
    # them as floats 0 to 1, within half a level.
    for name, tol in [("m.ply", 0), ("a.ply", 0), ("m.glb", 0), ("m.obj", 1)]:
        path = tmp_path / name
        mesh.save(path, ascii=name == "a.ply")
        loaded = trimesh.load(path, process=False)
        if isinstance(loaded, trimesh.Scene):
            (loaded,) = loaded.geometry.values()
        got = np.asarray(loaded.visual.vertex_colors)[:, :3].astype(int)
        assert got.shape == mesh.colors.shape, name
        assert np.abs(got - mesh.colors.astype(int)).max() <= tol, name
    # trimesh's OFF reader skips colours: the COFF vertex lines read by numpy.
    mesh.save(tmp_path / "m.off")
    lines = [l for l in (tmp_path / "m.off").read_text().splitlines() if not l.startswith("#")]
    assert lines[0] == "COFF"
    n = int(lines[1].split()[0])
    rows = np.array([l.split() for l in lines[2 : 2 + n]], dtype=float)
    assert np.array_equal(rows[:, 3:6].astype(int), mesh.colors.astype(int))
    assert (rows[:, 6] == 255).all()


def test_red_and_blue_arrays_blend_across_their_overlap() -> None:
    points = _grid()
    red = points[:, :40]
    blue = points[:, 20:]
    scans = rangefuse.ScanSet.from_arrays(
        [
            {"points": red, "colors": np.broadcast_to([255, 0, 0], red.shape), "name": "red"},
            {"points": blue, "colors": np.broadcast_to([0, 0, 255], blue.shape), "name": "blue"},
        ]
    )
    assert [rm.name for rm in scans] == ["red", "blue"]
    mesh = rangefuse.reconstruct(scans, align="off")
    x = mesh.vertices[:, 0]
    c = mesh.colors.astype(float)
    # Only the red scan reaches the left end, only the blue one the right end.
    assert (mesh.colors[x < -0.15] == [255, 0, 0]).all()
    assert (mesh.colors[x > 0.15] == [0, 0, 255]).all()
    # Across the overlap the share of blue rises with x (bins of one spacing).
    share = c[:, 2] / np.maximum(c[:, 0] + c[:, 2], 1)
    bins = np.arange(-0.1, 0.1, SPACING)
    means = [share[(x >= b) & (x < b + SPACING)].mean() for b in bins]
    assert all(b >= a - 1e-9 for a, b in zip(means, means[1:])), means
    assert means[0] < 0.1 and means[-1] > 0.9, means


def test_intensity_as_grey_and_bad_colour_arrays() -> None:
    points = _grid()
    scans = rangefuse.ScanSet.from_arrays(
        [{"points": points, "intensity": 1000 * (points[..., 0] + 1)}]
    )
    assert scans[0].colors is None
    mesh, report = rangefuse.reconstruct(
        scans, align="off", color="intensity", return_report=True
    )
    assert report["color"]["source"] == "intensity"
    lo, hi = report["color"]["intensity_range"]
    assert (mesh.colors[:, 0] == mesh.colors[:, 1]).all()
    assert (mesh.colors[:, 1] == mesh.colors[:, 2]).all()
    inner = np.abs(mesh.vertices[:, 0]) < 0.2
    expected = (1000 * (mesh.vertices[inner, 0] + 1) - lo) / (hi - lo) * 255
    # Measured: 0.49, the rounding to 8 bits.
    assert np.abs(mesh.colors[inner, 0] - expected).max() <= 0.5 + 1e-6
    with pytest.raises(rangefuse.ParameterError, match="color=rgb: no range map has colour"):
        rangefuse.reconstruct(scans, color="rgb")
    with pytest.raises(rangefuse.ParameterError, match="colors must be whole numbers"):
        rangefuse.ScanSet.from_arrays([{"points": points, "colors": np.full(points.shape, 300)}])
    with pytest.raises(rangefuse.ParameterError, match="colors have shape"):
        rangefuse.ScanSet.from_arrays([{"points": points, "colors": np.zeros((5, 3))}])


def test_the_picture_of_a_coloured_mesh_shows_its_colours(tmp_path: Path) -> None:
    points = _grid()
    half = points.shape[1] // 2
    colors = np.zeros(points.shape, dtype=np.uint8)
    colors[:, :half] = [220, 30, 30]
    colors[:, half:] = [30, 30, 220]
    scans = rangefuse.ScanSet.from_arrays([{"points": points, "colors": colors}])
    mesh = rangefuse.reconstruct(scans, align="off")
    img = rangefuse.render(mesh, view="front", size=200, legend=False)
    rgb = img.reshape(-1, 3).astype(int)
    reddish = ((rgb[:, 0] > rgb[:, 2] + 80) & (rgb[:, 1] < 120)).sum()
    bluish = ((rgb[:, 2] > rgb[:, 0] + 80) & (rgb[:, 1] < 120)).sum()
    # Each colour covers its half of the mesh's pixels (measured 11,142 each of
    # 22,780 drawn); a grey mesh gives neither.
    drawn = (rgb != 255).any(axis=1).sum()
    assert reddish > 0.45 * drawn and bluish > 0.45 * drawn, (reddish, bluish, drawn)
    # The CLI draws the saved mesh the same way.
    mesh.save(tmp_path / "m.ply")
    again = rangefuse.render(tmp_path / "m.ply", view="front", size=200, legend=False)
    assert np.array_equal(again, img)
