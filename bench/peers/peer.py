"""One step of the side-by-side benchmark, run as its own process by bench.py.

Each subcommand does one job so that its wall time and peak memory (measured around
the process by /usr/bin/time) are those of that job alone:

  export SCANS OUTDIR          rangefuse.load the scans and write the peers' inputs:
                               cloud.ply / cloud.pcd (union of the aligned range maps with
                               the normals rangefuse uses), ranges.ply (every range grid
                               triangulated in world space, concatenated), meta.json
  planes OUTDIR                write case (d): two shifted range grids + planes.conf + truth.ply
  cube OUT.obj EDGE            write a cube of edge EDGE centred at the origin
  pymeshlab FILTER IN OUT [k=v ...]   one pymeshlab filter on the mesh/cloud IN
  open3d-poisson IN OUT DEPTH  Open3D screened Poisson on the cloud IN
  reorient MLS.pcd CLOUD.pcd OUT.pcd  flip each normal of MLS.pcd to agree with the
                               normal of the nearest sample of CLOUD.pcd

Values of pymeshlab parameters: ints, floats, true/false, pct:X (PercentageValue) and
abs:X (PureValue).
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np


# --------------------------------------------------------------------------- files


def write_ply(path, points, normals=None, faces=None):
    """Binary little-endian PLY: float32 positions (+ normals), int32 triangles."""
    points = np.asarray(points, dtype=np.float32)
    n = len(points)
    cols = [points]
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {n}",
              "property float x", "property float y", "property float z"]
    if normals is not None:
        cols.append(np.asarray(normals, dtype=np.float32))
        header += ["property float nx", "property float ny", "property float nz"]
    nf = 0 if faces is None else len(faces)
    if faces is not None:
        header += [f"element face {nf}", "property list uchar int vertex_indices"]
    header.append("end_header")
    verts = np.ascontiguousarray(np.hstack(cols), dtype="<f4")
    tmp = path + ".part"
    with open(tmp, "wb") as f:
        f.write(("\n".join(header) + "\n").encode())
        f.write(verts.tobytes())
        if faces is not None:
            rec = np.zeros(nf, dtype=[("n", "u1"), ("v", "<i4", (3,))])
            rec["n"] = 3
            rec["v"] = faces
            f.write(rec.tobytes())
    os.replace(tmp, path)


def write_pcd(path, points, normals):
    """Binary PCD with the fields of pcl::PointNormal."""
    n = len(points)
    data = np.zeros((n, 7), dtype="<f4")
    data[:, :3] = points
    data[:, 3:6] = normals
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        "FIELDS x y z normal_x normal_y normal_z curvature\n"
        "SIZE 4 4 4 4 4 4 4\nTYPE F F F F F F F\nCOUNT 1 1 1 1 1 1 1\n"
        f"WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n"
    )
    tmp = path + ".part"
    with open(tmp, "wb") as f:
        f.write(header.encode())
        f.write(data.tobytes())
    os.replace(tmp, path)


def read_pcd(path):
    """Reads an ascii or binary PCD of float fields; returns {field: array}."""
    with open(path, "rb") as f:
        raw = f.read()
    hdr = {}
    pos = 0
    while True:
        end = raw.index(b"\n", pos)
        line = raw[pos:end].decode().strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, _, rest = line.partition(" ")
        hdr[key] = rest.split()
        if key == "DATA":
            break
    fields = hdr["FIELDS"]
    sizes = [int(s) for s in hdr["SIZE"]]
    types = hdr["TYPE"]
    counts = [int(c) for c in hdr.get("COUNT", ["1"] * len(fields))]
    n = int(hdr["POINTS"][0])
    kind = hdr["DATA"][0]
    code = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4",
            ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4"}
    # PCL pads with fields named "_": give each a unique name.
    fields = [f if f != "_" else f"_pad{i}" for i, f in enumerate(fields)]
    dt = np.dtype([(name, code[(t, s)], (c,)) for name, s, t, c in zip(fields, sizes, types, counts)])
    if kind == "binary":
        arr = np.frombuffer(raw, dtype=dt, count=n, offset=pos)
        return {name: arr[name][:, 0].astype(np.float64) for name in fields}
    if kind == "ascii":
        table = np.loadtxt(raw[pos:].decode().splitlines(), ndmin=2)
        out, col = {}, 0
        for name, c in zip(fields, counts):
            out[name] = table[:, col]
            col += c
        return out
    raise SystemExit(f"{path}: PCD data '{kind}' is not supported")


# ------------------------------------------------------------------------- export


def triangulate_grid(grid, pts, nrm):
    """Triangles of a range grid (two per full 2x2 cell, one when a corner is missing),
    dropping any with an edge longer than 4x the median grid edge; oriented like the
    sample normals."""
    g = np.asarray(grid)
    a, b = g[:-1, :-1].ravel(), g[:-1, 1:].ravel()
    c, d = g[1:, :-1].ravel(), g[1:, 1:].ravel()
    tris = []
    full = (a >= 0) & (b >= 0) & (c >= 0) & (d >= 0)
    tris.append(np.stack([a[full], c[full], b[full]], 1))
    tris.append(np.stack([b[full], c[full], d[full]], 1))
    for p, q, r, m in ((a, c, b, d), (b, c, d, a), (a, c, d, b), (a, d, b, c)):
        one = (p >= 0) & (q >= 0) & (r >= 0) & (m < 0)
        tris.append(np.stack([p[one], q[one], r[one]], 1))
    t = np.concatenate(tris).astype(np.int64)
    if len(t) == 0:
        return t
    e = np.stack([np.linalg.norm(pts[t[:, i]] - pts[t[:, (i + 1) % 3]], axis=1) for i in range(3)], 1)
    med = np.median(np.concatenate([e[:, 0], e[:, 2]]))
    t = t[e.max(1) <= 4.0 * med]
    fn = np.cross(pts[t[:, 1]] - pts[t[:, 0]], pts[t[:, 2]] - pts[t[:, 0]])
    flip = (fn * nrm[t].sum(1)).sum(1) < 0
    t[flip] = t[flip][:, [0, 2, 1]]
    return t


def export(scans, outdir):
    import rangefuse

    os.makedirs(outdir, exist_ok=True)
    ss = rangefuse.load(scans)
    P, N, F = [], [], []
    base = 0
    for rm in ss:
        p = rm.world_points()
        n = rm.normals
        if n is None:
            raise SystemExit(f"{rm.name}: no normals")
        P.append(p)
        N.append(n)
        grid = rm.grid
        if grid is not None:
            F.append(triangulate_grid(grid, p, n) + base)
        elif len(rm.faces):
            F.append(rm.faces.astype(np.int64) + base)
        base += len(p)
    P = np.concatenate(P)
    N = np.concatenate(N).astype(np.float64)
    N /= np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-30)
    F = np.concatenate(F) if F else np.zeros((0, 3), np.int64)
    write_ply(os.path.join(outdir, "cloud.ply"), P, N)
    write_ply(os.path.join(outdir, "ranges.ply"), P, N, F)
    write_pcd(os.path.join(outdir, "cloud.pcd"), P, N)
    lo, hi = P.min(0), P.max(0)
    meta = {
        "samples": int(len(P)),
        "range_maps": len(ss),
        "range_triangles": int(len(F)),
        "bounds": [lo.tolist(), hi.tolist()],
        "max_extent": float((hi - lo).max()),
        "diagonal": float(np.linalg.norm(hi - lo)),
    }
    with open(os.path.join(outdir, "meta.json"), "w") as f:
        json.dump(meta, f, indent=1)


# ------------------------------------------------------------------------- shapes


def write_range_grid_ply(path, w, h, pts, normal):
    """Stanford-style range grid PLY (obj_info num_cols/num_rows, range_grid element)
    with explicit normals, every cell filled; rows are y, columns x."""
    n = len(pts)
    lines = ["ply", "format ascii 1.0", f"obj_info num_cols {w}", f"obj_info num_rows {h}",
             f"element vertex {n}", "property float x", "property float y", "property float z",
             "property float nx", "property float ny", "property float nz",
             f"element range_grid {w * h}", "property list uchar int vertex_indices", "end_header"]
    body = [f"{p[0]:.7g} {p[1]:.7g} {p[2]:.7g} {normal[0]} {normal[1]} {normal[2]}" for p in pts]
    body += [f"1 {i}" for i in range(n)]
    with open(path, "w") as f:
        f.write("\n".join(lines + body) + "\n")


def planes(outdir):
    """Paper section 6 (Figures 4-7, case A): two parallel planes shifted by delta in z,
    overlapping over x in [0.6, 1.0]; the right one 1/3 denser. Same numbers as the
    two-plane test in crates/rangefuse/tests/reconstruct.rs (spacing 0.01, delta 0.01,
    width 0.5). The ground truth is the ideal merge: z = 0 left of the overlap, z = delta
    right of it, a linear ramp across it."""
    os.makedirs(outdir, exist_ok=True)
    s, delta = 0.01, 0.01
    sb = s / np.sqrt(4.0 / 3.0)
    for name, x0, x1, z, sp in (("left", 0.0, 1.0, 0.0, s), ("right", 0.6, 1.6, delta, sb)):
        w = int(round((x1 - x0) / sp)) + 1
        h = int(round(0.5 / sp)) + 1
        pts = [(x0 + c * sp, r * sp, z) for r in range(h) for c in range(w)]
        write_range_grid_ply(os.path.join(outdir, f"{name}.ply"), w, h, pts, (0, 0, 1))
    with open(os.path.join(outdir, "planes.conf"), "w") as f:
        f.write("bmesh left.ply 0 0 0 0 0 0 1\nbmesh right.ply 0 0 0 0 0 0 1\n")
    xs = np.concatenate([np.linspace(0.0, 0.6, 31), np.linspace(0.6, 1.0, 81)[1:], np.linspace(1.0, 1.6, 31)[1:]])
    zs = np.clip((xs - 0.6) / 0.4, 0.0, 1.0) * delta
    ys = np.linspace(0.0, 0.5, 26)
    V = np.array([(x, y, z) for y in ys for x, z in zip(xs, zs)])
    nx = len(xs)
    F = []
    for j in range(len(ys) - 1):
        for i in range(nx - 1):
            a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i, (j + 1) * nx + i + 1
            F += [(a, b, d), (a, d, c)]
    write_ply(os.path.join(outdir, "truth.ply"), V, None, np.array(F))


def cube(path, edge):
    e = edge / 2.0
    v = [(x, y, z) for x in (-e, e) for y in (-e, e) for z in (-e, e)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    with open(path, "w") as f:
        for p in v:
            f.write(f"v {p[0]} {p[1]} {p[2]}\n")
        for q in quads:
            f.write("f " + " ".join(str(i + 1) for i in q) + "\n")


# -------------------------------------------------------------------------- peers


def note(out, **kv):
    """Writes facts about the run beside the output (read back by bench.py)."""
    with open(out + ".json", "w") as f:
        json.dump(kv, f)


def drop_nonfinite(V, F):
    """Removes non-finite vertices and the faces using them; returns (V, F, removed)."""
    ok = np.isfinite(V).all(1)
    if ok.all():
        return V, F, 0
    remap = -np.ones(len(V), np.int64)
    remap[ok] = np.arange(ok.sum())
    F = remap[F]
    F = F[(F >= 0).all(1)]
    return V[ok], F, int((~ok).sum())


def run_pymeshlab(filt, src, out, params):
    import pymeshlab

    kw = {}
    for item in params:
        k, _, v = item.partition("=")
        if v.startswith("pct:"):
            kw[k] = pymeshlab.PercentageValue(float(v[4:]))
        elif v.startswith("abs:"):
            kw[k] = pymeshlab.PureValue(float(v[4:]))
        elif v in ("true", "false"):
            kw[k] = v == "true"
        else:
            kw[k] = int(v) if v.lstrip("-").isdigit() else float(v)
    ms = pymeshlab.MeshSet()
    t0 = time.perf_counter()
    ms.load_new_mesh(src)
    t1 = time.perf_counter()
    getattr(ms, filt)(**kw)
    t2 = time.perf_counter()
    m = ms.current_mesh()
    V, F = m.vertex_matrix(), m.face_matrix()
    if len(F) == 0:
        raise SystemExit(f"{filt}: the output has no triangles")
    V, F, bad = drop_nonfinite(V, F)
    write_ply(out, V, None, F)
    note(out, load_s=t1 - t0, core_s=t2 - t1, nonfinite_removed=bad)


def run_open3d_poisson(src, out, depth):
    import open3d as o3d

    t0 = time.perf_counter()
    pcd = o3d.io.read_point_cloud(src)
    if not pcd.has_normals():
        raise SystemExit(f"{src}: no normals")
    t1 = time.perf_counter()
    mesh, _dens = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=int(depth))
    t2 = time.perf_counter()
    V, F = np.asarray(mesh.vertices), np.asarray(mesh.triangles)
    if len(F) == 0:
        raise SystemExit("open3d poisson: the output has no triangles")
    write_ply(out, V, None, F)
    note(out, load_s=t1 - t0, core_s=t2 - t1, nonfinite_removed=0)


def reorient(mls, cloud, out):
    from scipy.spatial import cKDTree

    a = read_pcd(mls)
    b = read_pcd(cloud)
    P = np.stack([a["x"], a["y"], a["z"]], 1)
    N = np.stack([a["normal_x"], a["normal_y"], a["normal_z"]], 1)
    Q = np.stack([b["x"], b["y"], b["z"]], 1)
    M = np.stack([b["normal_x"], b["normal_y"], b["normal_z"]], 1)
    ok = np.isfinite(P).all(1) & np.isfinite(N).all(1)
    P, N = P[ok], N[ok]
    _, idx = cKDTree(Q).query(P, k=1)
    flip = (N * M[idx]).sum(1) < 0
    N[flip] *= -1.0
    write_pcd(out, P, N)


def main(argv):
    cmd, args = argv[0], argv[1:]
    if cmd == "export":
        export(args[0], args[1])
    elif cmd == "planes":
        planes(args[0])
    elif cmd == "cube":
        cube(args[0], float(args[1]))
    elif cmd == "pymeshlab":
        run_pymeshlab(args[0], args[1], args[2], args[3:])
    elif cmd == "open3d-poisson":
        run_open3d_poisson(args[0], args[1], args[2])
    elif cmd == "reorient":
        reorient(args[0], args[1], args[2])
    else:
        raise SystemExit(f"peer.py: unknown command {cmd}")


if __name__ == "__main__":
    main(sys.argv[1:])
