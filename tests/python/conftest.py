"""Shared fixtures of the Python tests: the bundled demo scans and a small PLY writer.

Tests write only to pytest's ``tmp_path``.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path
from typing import Callable, Optional, Sequence

import pytest

REPO = Path(__file__).resolve().parents[2]

#: The bundled demo scans (part of every checkout).
BUNNY_CONF = REPO / "data" / "bunny" / "bun.conf"


@pytest.fixture(scope="session")
def bunny_conf() -> Path:
    assert BUNNY_CONF.is_file(), f"{BUNNY_CONF} is missing from this checkout"
    return BUNNY_CONF


def _fmt(v: float) -> str:
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(float(v))


def write_ply(
    path: Path,
    points: Sequence[Sequence[float]],
    *,
    normals: Optional[Sequence[Sequence[float]]] = None,
    confidence: Optional[Sequence[float]] = None,
    faces: Optional[Sequence[Sequence[int]]] = None,
    grid: Optional[Sequence[Sequence[int]]] = None,
    binary: bool = False,
    double: bool = False,
) -> Path:
    """Writes a PLY file: vertices (``x y z`` [``nx ny nz``] [``confidence``]), optional
    ``face`` lists and an optional ``range_grid`` given as rows of sample indices with
    -1 for holes. ``double`` stores coordinates as float64."""
    ct = "double" if double else "float"
    props = [("x", ct), ("y", ct), ("z", ct)]
    if normals is not None:
        props += [("nx", "float"), ("ny", "float"), ("nz", "float")]
    if confidence is not None:
        props += [("confidence", "float")]
    rows = []
    for i, p in enumerate(points):
        r = list(p)
        if normals is not None:
            r += list(normals[i])
        if confidence is not None:
            r.append(confidence[i])
        rows.append(r)
    head = ["ply", "format " + ("binary_little_endian" if binary else "ascii") + " 1.0"]
    head.append("comment written by the rangefuse Python tests")
    if grid is not None:
        head += [f"obj_info num_cols {len(grid[0])}", f"obj_info num_rows {len(grid)}"]
    head.append(f"element vertex {len(rows)}")
    head += [f"property {t} {n}" for n, t in props]
    if faces is not None:
        head += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    if grid is not None:
        head += [
            f"element range_grid {len(grid) * len(grid[0])}",
            "property list uchar int vertex_indices",
        ]
    head.append("end_header")
    cells = [c for row in grid for c in row] if grid is not None else []
    with open(path, "wb") as f:
        f.write(("\n".join(head) + "\n").encode())
        if binary:
            codes = "".join("d" if t == "double" else "f" for _, t in props)
            for r in rows:
                f.write(struct.pack("<" + codes, *r))
            for face in faces or []:
                f.write(struct.pack(f"<B{len(face)}i", len(face), *face))
            for c in cells:
                f.write(struct.pack("<B", 0) if c < 0 else struct.pack("<Bi", 1, c))
        else:
            for r in rows:
                f.write((" ".join(_fmt(v) for v in r) + "\n").encode())
            for face in faces or []:
                f.write((" ".join(str(v) for v in [len(face), *face]) + "\n").encode())
            for c in cells:
                f.write(b"0\n" if c < 0 else f"1 {c}\n".encode())
    return path


@pytest.fixture
def ply() -> Callable[..., Path]:
    """The PLY writer (see :func:`write_ply`)."""
    return write_ply


def plane(n: int = 5, spacing: float = 0.01, z: float = 0.0) -> list[list[float]]:
    """``n x n`` samples of the plane ``z`` in row-major order."""
    return [[c * spacing, r * spacing, z] for r in range(n) for c in range(n)]


@pytest.fixture
def plane_points() -> Callable[..., list[list[float]]]:
    """The plane sample maker (see :func:`plane`)."""
    return plane
