"""rangefuse.load on the scanner formats (io/ptx.rs, io/xyz.rs, io/las.rs, io/mlp.rs,
io/e57.rs, io/kind.rs), on small files written by the tests, and the exceptions their
damaged forms raise."""

from __future__ import annotations

import math
import struct
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
import pytest

import rangefuse
from rangefuse import (
    EmptyScanError,
    FormatError,
    MissingScanError,
    RangefuseWarning,
    TransformError,
    UnsupportedInputError,
)


def rot_z(angle: float, t: Sequence[float]) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:3, 3] = t
    return m


def grid_points(cols: int, rows: int) -> list[Optional[tuple[float, float, float]]]:
    """A wavy sheet in front of the scanner, column-major; the first cell is a hole."""
    out: list[Optional[tuple[float, float, float]]] = []
    for c in range(cols):
        for r in range(rows):
            if c == 0 and r == 0:
                out.append(None)
            else:
                x, y = 0.01 * c, 0.01 * r
                out.append((x, y, 2.0 + 0.01 * math.sin(10 * x)))
    return out


def nums(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def ptx_block(cols: int, rows: int, m: np.ndarray, pts) -> str:
    """One PTX scan: the header (row-vector matrix: the transpose of ``m``) and its cells."""
    lines = [str(cols), str(rows), nums(m[:3, 3])]
    lines += [nums(m[:3, c]) for c in range(3)]
    lines += [nums(m[:, c]) for c in range(4)]
    for p in pts:
        lines.append("0 0 0 0.5" if p is None else f"{p[0]!r} {p[1]!r} {p[2]!r} 0.25")
    return "\n".join(lines) + "\n"


def write_las(path: Path, pts: np.ndarray, intensity: int = 9, scale: float = 1e-4) -> Path:
    """A LAS 1.2 file, point format 0, written field by field."""
    lo = pts.min(axis=0)
    hi = pts.max(axis=0)
    offset = np.floor(lo)
    n = len(pts)
    header = b"LASF" + struct.pack("<HH", 0, 0) + bytes(16) + bytes([1, 2])
    header += b"rangefuse test".ljust(32, b"\0") + b"test_formats.py".ljust(32, b"\0")
    header += struct.pack("<HHHIIBHI", 1, 2026, 227, 227, 0, 0, 20, n)
    header += struct.pack("<5I", n, 0, 0, 0, 0)
    header += struct.pack("<3d", scale, scale, scale) + struct.pack("<3d", *offset)
    header += struct.pack("<6d", hi[0], lo[0], hi[1], lo[1], hi[2], lo[2])
    assert len(header) == 227
    q = np.round((pts - offset) / scale).astype("<i4")
    body = b"".join(
        struct.pack("<iiiHBBbBH", int(x), int(y), int(z), intensity, 9, 1, 0, 0, 0) for x, y, z in q
    )
    path.write_bytes(header + body)
    return path


def test_ptx_two_scans_with_transforms_grids_and_holes(tmp_path):
    cols, rows = 6, 5
    pts = grid_points(cols, rows)
    m0 = rot_z(0.3, [1.0, 2.0, 3.0])
    m1 = rot_z(-1.1, [-4.0, 0.5, 0.0])
    p = tmp_path / "stations.ptx"
    p.write_text(ptx_block(cols, rows, m0, pts) + ptx_block(cols, rows, m1, pts))
    s = rangefuse.load(p)
    assert [rm.name for rm in s] == ["stations-0", "stations-1"]
    valid = np.array([q for q in pts if q is not None])
    for rm, m in zip(s, (m0, m1)):
        assert rm.grid_shape == (rows, cols)
        g = rm.grid
        assert g[0, 0] == -1
        want = valid @ m[:3, :3].T + m[:3, 3]
        np.testing.assert_allclose(rm.world_points(), want, atol=1e-5)
        np.testing.assert_allclose(rm.transform, m, atol=1e-12)
        # Cell (row 2, column 3) holds the sample of that cell.
        q = pts[3 * rows + 2]
        np.testing.assert_allclose(rm.world_points()[g[2, 3]], m[:3, :3] @ q + m[:3, 3], atol=1e-5)
        np.testing.assert_allclose(rm.confidence, 0.25)
        assert rm.normal_source == "grid"


def test_xyz_pts_las_and_mlp(tmp_path, ply):
    pts = np.array([q for q in grid_points(8, 8) if q is not None])
    n = len(pts)
    x = tmp_path / "cloud.txt"
    x.write_text("".join(f"{a} {b} {c}\n" for a, b, c in pts))
    s = rangefuse.load(x)
    assert len(s) == 1 and s.num_samples == n
    np.testing.assert_allclose(s[0].world_points(), pts, atol=1e-6)
    pts_file = tmp_path / "two.pts"
    half = n // 2
    pts_file.write_text(
        f"{half}\n"
        + "".join(f"{a} {b} {c} -5 1 2 3\n" for a, b, c in pts[:half])
        + f"{n - half}\n"
        + "".join(f"{a} {b} {c} 7 1 2 3\n" for a, b, c in pts[half:])
    )
    s = rangefuse.load(pts_file)
    assert [len(rm) for rm in s] == [half, n - half]
    np.testing.assert_array_equal(s[1].attributes["intensity"], 7.0)
    assert s[1].confidence is None
    geo = pts + [600_000.0, 5_000_000.0, 200.0]
    las = write_las(tmp_path / "geo.las", geo)
    s = rangefuse.load(las)
    assert s.origin != (0.0, 0.0, 0.0)
    np.testing.assert_allclose(s[0].world_points(), geo, atol=1e-4)
    np.testing.assert_array_equal(s[0].attributes["intensity"], 9.0)
    # A MeshLab project placing a PLY and the LAS file.
    ply(tmp_path / "local.ply", pts.tolist())
    m = rot_z(0.7, [0.1, 0.2, 0.3])
    rows = "\n".join(nums(r) for r in m)
    mlp = tmp_path / "project.mlp"
    mlp.write_text(
        "<!DOCTYPE MeshLabDocument>\n<MeshLabProject>\n <MeshGroup>\n"
        f'  <MLMesh label="a" filename="local.ply">\n   <MLMatrix44>\n{rows}\n</MLMatrix44>\n  </MLMesh>\n'
        '  <MLMesh label="b" filename="geo.las"><MLMatrix44>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</MLMatrix44></MLMesh>\n'
        " </MeshGroup>\n</MeshLabProject>\n"
    )
    s = rangefuse.load(mlp)
    assert [rm.name for rm in s] == ["local", "geo"]
    np.testing.assert_allclose(s[0].world_points(), pts @ m[:3, :3].T + m[:3, 3], atol=1e-4)


def test_a_lying_extension_is_read_by_its_content_with_a_warning(tmp_path):
    p = tmp_path / "scan.ply"
    p.write_text("0 0 0\n1 0 0\n0 1 0\n1 1 0\n")
    with pytest.warns(RangefuseWarning, match="the extension says PLY but the content is XYZ"):
        s = rangefuse.load(p)
    assert s.num_samples == 4


@pytest.mark.parametrize(
    "name, content, cls, match",
    [
        ("bad.e57", b"ASTM-E57" + bytes(60), FormatError, "bad.e57"),
        ("cut.las", b"LASF" + bytes(20), FormatError, "cut.las: header"),
        ("cut.ptx", b"2\n2\n0 0 0\n1 0 0\n", FormatError, "cut.ptx: line 5: file ends inside a PTX header"),
        ("bad.xyz", b"0 0 0\n1 1\n", FormatError, "bad.xyz: line 2: 2 numbers"),
        ("bad.mlp", b"<MeshLabProject><MeshGroup></MeshLabProject>", FormatError, "bad.mlp: line 1: not well-formed XML"),
        ("none.pts", b"# only a comment\n", EmptyScanError, "none.pts"),
        ("empty.ptx", b"1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n0 0 0 0.5\n", EmptyScanError, "empty.ptx"),
        ("flat.ptx", b"1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 0 0 0\n0 0 1 0\n0 0 0 1\n1 2 3 0.5\n", TransformError, "flat.ptx: line 7: matrix is singular"),
        ("notes.bin", b"\x00\x01\x02", UnsupportedInputError, "notes.bin: unsupported input"),
    ],
)
def test_damaged_files_raise_the_specific_exception(tmp_path, name, content, cls, match):
    p = tmp_path / name
    p.write_bytes(content)
    with pytest.raises(cls, match=match) as e:
        rangefuse.load(p)
    assert "\n" not in str(e.value)


def test_a_project_naming_a_missing_scan(tmp_path):
    p = tmp_path / "p.mlp"
    p.write_text('<MeshLabProject>\n<MeshGroup>\n<MLMesh filename="gone.e57"/>\n</MeshGroup>\n</MeshLabProject>\n')
    with pytest.raises(MissingScanError, match="p.mlp: line 3: .*gone.e57 does not exist"):
        rangefuse.load(p)
