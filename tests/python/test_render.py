"""rangefuse.render: the pictures of ``rangefuse render``, from Python."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rangefuse
from conftest import write_ply
from rangefuse._rangefuse import _run_cli
from spheres import uv_sphere

# Small pictures: the PNG reader below is plain Python.
SMALL = {"size": "96x80", "supersample": 1}


def read_png(path: Path) -> np.ndarray:
    """The pixels of an 8-bit RGB PNG (what the renderer writes), undoing the five
    scanline filters."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat = 8, b""
    width = height = 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", body[:10])
            assert (depth, color) == (8, 2)
        elif kind == b"IDAT":
            idat += body
    raw = zlib.decompress(idat)
    stride = 3 * width
    out = np.zeros((height, stride), np.uint8)
    prev = [0] * stride
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)]
        cur = [0] * stride
        for x in range(stride):
            a = cur[x - 3] if x >= 3 else 0
            b = prev[x]
            c = prev[x - 3] if x >= 3 else 0
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = b
            elif f == 3:
                p = (a + b) // 2
            else:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            cur[x] = (line[x] + p) & 255
        out[y] = cur
        prev = cur
    return out.reshape(height, width, 3)


@pytest.fixture(scope="module")
def sphere_ply(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A bumpy sphere mesh with the vertex property ``confidence`` (its height)."""
    v, f = uv_sphere(16, 32, bump=0.1)
    path = tmp_path_factory.mktemp("render") / "sphere.ply"
    return write_ply(path, v.tolist(), confidence=v[:, 2].tolist(), faces=f.tolist(), binary=True)


def cli_args(options: dict[str, Any]) -> list[str]:
    """The command line's flags of Python keywords."""
    args = []
    for k, v in options.items():
        flag = "--" + k.replace("_", "-")
        if k == "legend":
            if not v:
                args.append("--no-legend")
        elif v is True:
            args.append(flag)
        elif isinstance(v, (tuple, list)):
            args += [flag, ",".join(str(x) for x in v)]
        else:
            args += [flag, str(v)]
    return args


# One case per option, each away from its default.
CASES = {
    "attribute": {"attribute": "confidence"},
    "view": {"view": "30,20"},
    "views": {"views": 4},
    "size": {"size": "80x96"},
    "shading": {"shading": "flat"},
    "points": {"points": True},
    "point_size": {"points": True, "point_size": 3.0},
    "range": {"attribute": "confidence", "range": (-0.2, 0.4)},
    "ramp": {"attribute": "confidence", "ramp": "grey"},
    "supersample": {"supersample": 3},
    "up": {"up": "-z"},
    "legend": {"attribute": "confidence", "legend": False},
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_option_draws_what_the_command_draws(case: str, sphere_ply: Path, tmp_path: Path) -> None:
    options = {**SMALL, **CASES[case]}
    png = tmp_path / "py.png"
    img = rangefuse.render(sphere_ply, output=png, **options)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    # The array is the PNG written, and the PNG is the command's, byte for byte.
    assert np.array_equal(read_png(png), img)
    cli = tmp_path / "cli.png"
    assert _run_cli(["rangefuse", "-q", "render", str(sphere_ply), "-o", str(cli), *cli_args(options)]) == 0
    assert cli.read_bytes() == png.read_bytes(), case
    # Each option changes the picture (the base of a legend case has the attribute).
    base = {**SMALL, **({"attribute": "confidence"} if case in ("range", "ramp", "legend") else {})}
    if case == "point_size":
        base["points"] = True
    assert not np.array_equal(img, rangefuse.render(sphere_ply, **base)), case


def test_sizes_and_defaults(sphere_ply: Path) -> None:
    assert rangefuse.render(sphere_ply, size=(120, 90), supersample=1).shape == (90, 120, 3)
    assert rangefuse.render(sphere_ply, size=64, supersample=1).shape == (64, 64, 3)
    assert rangefuse.render(sphere_ply, supersample=1).shape == (1024, 1024, 3)
    a = rangefuse.render(sphere_ply, up=(0, 0, 1), **SMALL)
    assert np.array_equal(a, rangefuse.render(sphere_ply, up="z", **SMALL))
    a = rangefuse.render(sphere_ply, attribute="confidence", range="-0.2,0.4", **SMALL)
    assert np.array_equal(a, rangefuse.render(sphere_ply, attribute="confidence", range=(-0.2, 0.4), **SMALL))
    # The same bytes on any number of threads.
    one = rangefuse.render(sphere_ply, views=2, threads=1, **SMALL)
    assert np.array_equal(one, rangefuse.render(sphere_ply, views=2, threads=2, **SMALL))


def test_a_scan_set_is_splatted_as_its_file_is(tmp_path: Path) -> None:
    v, _ = uv_sphere(16, 32, bump=0.1)
    upper = v[v[:, 2] > -0.2]
    n = upper / np.linalg.norm(upper, axis=1, keepdims=True)
    path = write_ply(tmp_path / "cap.ply", upper.tolist(), normals=n.tolist(), confidence=upper[:, 0].tolist())
    scans = rangefuse.load(path, normals=False)
    for which in (scans, scans[0]):
        img = rangefuse.render(which, attribute="confidence", **SMALL)
        assert np.array_equal(img, rangefuse.render(path, attribute="confidence", **SMALL))
    assert not np.array_equal(img, rangefuse.render(scans, **SMALL))
    with pytest.raises(rangefuse.ParameterError, match="no vertex property 'nope'.*confidence"):
        rangefuse.render(scans, attribute="nope")


def test_a_mesh_is_drawn_as_its_saved_file(tmp_path: Path) -> None:
    v, f = uv_sphere(24, 48)
    sim = tmp_path / "sim"
    rangefuse.simulate((v, f), sim, views=4, width=120, height=90, seed=2)
    mesh = rangefuse.reconstruct(rangefuse.load(sim / "scans.conf"), align="off", resolution=24)
    mesh.save(tmp_path / "m.ply")
    for options in ({}, {"attribute": "quality"}):
        img = rangefuse.render(mesh, **options, **SMALL)
        assert np.array_equal(img, rangefuse.render(tmp_path / "m.ply", **options, **SMALL))
    # (vertices, faces) arrays are a mesh too.
    arrays = rangefuse.render((mesh.vertices, mesh.faces), **SMALL)
    assert arrays.shape == (80, 96, 3) and (arrays != 255).any()
    with pytest.raises(rangefuse.ParameterError, match="no vertex property 'weight'.*quality"):
        rangefuse.render(mesh, attribute="weight")


def test_bad_options_are_refused_before_any_work(sphere_ply: Path, tmp_path: Path) -> None:
    with pytest.raises(rangefuse.ParameterError, match="range.*attribute"):
        rangefuse.render(sphere_ply, range=(0, 1))
    with pytest.raises(rangefuse.ParameterError, match="size '9by9'"):
        rangefuse.render(sphere_ply, size="9by9")
    with pytest.raises(rangefuse.ParameterError, match="shading = 'glossy'"):
        rangefuse.render(sphere_ply, shading="glossy")
    with pytest.raises(rangefuse.ParameterError, match="views"):
        rangefuse.render(sphere_ply, views=0)
    with pytest.raises(rangefuse.ParameterError, match="no vertex property 'nope'"):
        rangefuse.render(sphere_ply, attribute="nope")
    with pytest.raises(FileNotFoundError):
        rangefuse.render(tmp_path / "missing.ply")
    with pytest.raises(TypeError, match="ScanSet or RangeMap"):
        rangefuse.render(42)
    assert not list(tmp_path.iterdir())
