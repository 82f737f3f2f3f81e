#!/usr/bin/env python3
"""A procedural building facade and a scanning campaign of it, for bench/big.sh.

Writes two files:

- the facade, a binary PLY triangle mesh: a height field over the wall plane (x along
  the street, y up, z out of the wall towards the street, metres) sampled every `cell`
  metres and cut into two triangles per cell. Floors with a moulded band at each floor
  line, rows of recessed windows with sills and a mullion cross, pilasters, a recessed
  door every few bays on the ground floor, and stone courses with mortar joints a few
  millimetres deep on the wall. At the defaults (60 m by 15 m, 2 cm cells) that is
  2.25 million vertices and 4.5 million triangles.
- a viewpoint file for `rangefuse simulate --viewpoints`: one scanner position per line,
  `px py pz tx ty tz ux uy uz`, on a grid of `columns` by `rows` stations in front of
  the wall, each looking at its own patch of the wall from `distance` metres with a
  seeded random yaw and pitch, so that neighbouring views overlap and see the window
  reveals from both sides, as a campaign of a real facade does.

Only the Python standard library is used, so the script runs before any virtualenv.

    python3 bench/big/facade.py --mesh facade.ply --viewpoints views.txt
"""

import argparse
import math
import random
import struct
import sys


def depth(x, y, width, height):
    """The wall's relief at (x, y): z in metres (0 is the wall's face)."""
    floor_h = 3.0
    bay = 3.0
    floor = int(y // floor_h)
    fy = y - floor * floor_h
    bays = int(width // bay)
    margin = (width - bays * bay) / 2.0
    bx = x - margin
    b = int(bx // bay) if bx >= 0 else -1
    fx = bx - b * bay if 0 <= b < bays else -1.0

    # Pilasters every fourth bay boundary: 0.5 m wide, 0.12 m proud.
    if 0 <= bx <= bays * bay:
        k = round(bx / (4 * bay))
        if abs(bx - k * 4 * bay) < 0.25:
            return 0.12

    # The band at each floor line (not at the ground): 0.3 m high, a rounded profile
    # 0.15 m proud.
    for line in range(1, int(height // floor_h) + 1):
        d = y - line * floor_h
        if -0.15 <= d <= 0.15:
            return 0.15 * math.cos(d / 0.15 * math.pi / 2.0) ** 0.5

    if fx >= 0:
        # A door, 1.2 m by 2.4 m, 0.4 m deep, in every fifth bay of the ground floor.
        if floor == 0 and b % 5 == 2:
            if 0.9 <= fx <= 2.1 and fy <= 2.4:
                return -0.4
        else:
            # A window, 1.4 m by 1.8 m, 0.25 m deep, with a mullion cross 6 cm wide
            # set 0.05 m behind the wall's face, and a sill below it.
            if 0.8 <= fx <= 2.2 and 0.7 <= fy <= 2.5:
                if abs(fx - 1.5) < 0.03 or abs(fy - 1.9) < 0.03:
                    return -0.05
                return -0.25
            if 0.7 <= fx <= 2.3 and 0.62 <= fy < 0.7:
                return 0.06

    # Stone courses 0.3 m high, blocks 0.6 m long, each course offset by half a block;
    # mortar joints 1 cm wide and 4 mm deep.
    course = int(y // 0.3)
    cy = y - course * 0.3
    cx = (x + (0.3 if course % 2 else 0.0)) % 0.6
    if cy < 0.01 or cx < 0.01:
        return -0.004
    return 0.0


def write_mesh(path, width, height, cell):
    nx = int(round(width / cell)) + 1
    ny = int(round(height / cell)) + 1
    nv = nx * ny
    nf = 2 * (nx - 1) * (ny - 1)
    with open(path, "wb") as f:
        f.write(
            (
                "ply\nformat binary_little_endian 1.0\n"
                "comment rangefuse bench/big/facade.py: a procedural building facade\n"
                f"element vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n"
                f"element face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
            ).encode()
        )
        for j in range(ny):
            y = min(j * cell, height)
            row = []
            for i in range(nx):
                x = min(i * cell, width)
                row.append(x)
                row.append(y)
                row.append(depth(x, y, width, height))
            f.write(struct.pack(f"<{len(row)}f", *row))
        tri = struct.Struct("<Biii")
        for j in range(ny - 1):
            out = bytearray()
            for i in range(nx - 1):
                a = j * nx + i
                b, c, d = a + 1, a + nx, a + nx + 1
                # Counter-clockwise seen from +z (the street): normals point out.
                out += tri.pack(3, a, b, d)
                out += tri.pack(3, a, d, c)
            f.write(out)
    return nv, nf


def write_viewpoints(path, width, height, columns, rows, distance, seed, yaw, pitch):
    rng = random.Random(seed)
    lines = []
    for r in range(rows):
        for c in range(columns):
            tx = width * (c + 0.5) / columns + rng.uniform(-0.2, 0.2) * width / columns
            ty = height * (r + 0.5) / rows + rng.uniform(-0.2, 0.2) * height / rows
            a = math.radians(rng.uniform(-yaw, yaw))
            e = math.radians(rng.uniform(-pitch, pitch))
            dx, dy, dz = math.sin(a) * math.cos(e), math.sin(e), math.cos(a) * math.cos(e)
            px, py, pz = tx + distance * dx, ty + distance * dy, distance * dz
            lines.append(f"{px:.6f} {py:.6f} {pz:.6f} {tx:.6f} {ty:.6f} 0 0 1 0\n")
    with open(path, "w") as f:
        f.writelines(lines)
    return len(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--mesh", required=True, help="output facade mesh (.ply)")
    p.add_argument("--viewpoints", required=True, help="output viewpoint file")
    p.add_argument("--width", type=float, default=60.0, help="facade width, m")
    p.add_argument("--height", type=float, default=15.0, help="facade height, m")
    p.add_argument("--cell", type=float, default=0.02, help="mesh cell, m")
    p.add_argument("--columns", type=int, default=50, help="scanner stations along the street")
    p.add_argument("--rows", type=int, default=20, help="scanner stations up the wall")
    p.add_argument("--distance", type=float, default=3.0, help="scanner distance to the wall, m")
    p.add_argument("--yaw", type=float, default=20.0, help="largest random yaw, degrees")
    p.add_argument("--pitch", type=float, default=15.0, help="largest random pitch, degrees")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    for name in ("width", "height", "cell", "distance"):
        if not getattr(a, name) > 0:
            sys.exit(f"facade.py: --{name} must be > 0")
    if a.columns < 1 or a.rows < 1:
        sys.exit("facade.py: --columns and --rows must be >= 1")
    nv, nf = write_mesh(a.mesh, a.width, a.height, a.cell)
    nviews = write_viewpoints(
        a.viewpoints, a.width, a.height, a.columns, a.rows, a.distance, a.seed, a.yaw, a.pitch
    )
    print(
        f"{a.mesh}: facade {a.width:g} x {a.height:g} m, {nv:,} vertices, {nf:,} triangles; "
        f"{a.viewpoints}: {nviews} views from {a.distance:g} m"
    )


if __name__ == "__main__":
    main()
