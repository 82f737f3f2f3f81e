"""Side-by-side benchmark of rangefuse against the tools a scanning practitioner would
pick instead (pymeshlab, Open3D, PCL), on seven cases (the last at three resolutions),
every tool run as its own process.

Run through bench/peers/run.sh (which sets up the environment); see bench/README.md.

  run.sh [--cases a,b,c,d,e,f,g50,g100,g200] [--tools rangefuse,poisson8,...] [--timeout 120] [--save]
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import re
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

# rangefuse configurations, one row each: (label, extra `rangefuse reconstruct` arguments).
# Add a row with one line, e.g. ("rangefuse rimls+emc", ["--operator", "rimls", "--extractor", "emc"]).
# The first row is plain `rangefuse reconstruct`: the defaults (`--align auto`, `--smoothing
# auto`). `--align off` and `--align on` show what the registration check decides;
# `--smoothing 1.5` is the support of the defaults before `--smoothing auto`.
RANGEFUSE_CONFIGS = [
    ("rangefuse", []),
    ("rangefuse --align off", ["--align", "off"]),
    ("rangefuse --align on", ["--align", "on"]),
    ("rangefuse --smoothing 1.5", ["--smoothing", "1.5"]),
    ("rangefuse --adaptive", ["--adaptive"]),
    ("rangefuse --operator rimls --extractor emc", ["--operator", "rimls", "--extractor", "emc"]),
]

# Case (g): the real bunny scans of (a) at these `--resolution`s (cells along the longest
# side of the samples' bounds), one case each (g50, g100, g200) so that each has its own
# voxel, matched peers and table. Only the default rangefuse row runs there (with the
# resolution), and ball pivoting is left out: its automatic radius does not depend on the
# voxel, so its result is that of (a).
RESOLUTIONS = (50, 100, 200)

# Peers, in table order. Each is selected by its name or its group with --tools.
PEERS = [
    # name, group
    ("poisson8", "pymeshlab"),
    ("poisson10", "pymeshlab"),
    ("apss", "pymeshlab"),
    ("rimls", "pymeshlab"),
    ("vcg", "pymeshlab"),
    ("bpa", "pymeshlab"),
    ("o3d-poisson", "open3d"),
    ("pcl-mls", "pcl"),
    ("pcl-poisson", "pcl"),
]

# The bundled scans and Stanford's reconstruction (byte for byte the repository's).
ZIPPER = os.path.join(REPO, "data", "bunny", "reconstruction", "bun_zipper.ply")
BUNNY_CONF = os.path.join(REPO, "data", "bunny", "bun.conf")

CASES = {
    "a": "real Stanford bunny scans (10 range maps, bun.conf) against Stanford's bun_zipper.ply",
    "b": "`rangefuse simulate` of bun_zipper.ply, 10 views of 400 x 300, noise 1e-4 of the diagonal, "
         "per-view misalignment 0.2 deg and 0.002 of the diagonal (registered poses)",
    "c": "the samples of (b) at their true poses (no misalignment)",
    "d": "the paper's two shifted planes (section 6, case A): spacing 0.01, shift 0.01, "
         "right plane 1/3 denser, overlap x in [0.6, 1.0]; truth = ideal merge (linear ramp "
         "across the overlap)",
    "e": "`rangefuse simulate` of a cube (edge 0.1), 6 views of 320 x 240, default noise, true poses: sharp edges",
    "f": "`rangefuse simulate` of bun_zipper.ply as (b), with per-view noise spread over a factor 10 "
         "(`--noise-spread 10`: each view's noise 1e-4 of the diagonal times 10^(u - 1/2), u uniform) and "
         "per-view resolution spread (`--resolution-spread 0.9`: grids drawn from 262 x 197 to 503 x 377 "
         "with seed 1, 1.9x in spacing and 3.7x in samples per area between views), at the true poses",
    **{f"g{r}": f"the real bunny scans of (a) at `--resolution {r}` (rangefuse's voxel = largest extent / {r}; "
                "every peer matched to it)" for r in RESOLUTIONS},
}

# Noise and resolution spread of case (f).
# The grid scale is drawn uniformly from [1 - s, 1 + s]; with seed 1 the ten draws span
# 0.66 to 1.26 at s = 0.9 (0.875 to 1.095 at s = 0.33): 0.9 gives the factor-4 spread in
# samples per unit area the issue asks for.
NOISE_SPREAD, RESOLUTION_SPREAD = 10, 0.9


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def rf_bin():
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
    return os.path.join(target, "release", "rangefuse")


def run_timed(cmd, timeout, cwd=None, log_path=None):
    """Runs cmd under /usr/bin/time in its own process group. Returns (status, wall s,
    peak KiB, tail of stderr); status is "ok", "timeout" or "failed (exit N)"."""
    tfile = os.path.join(cwd or "/tmp", f".time-{os.getpid()}-{time.monotonic_ns()}")
    full = ["/usr/bin/time", "-f", "%e %M", "-o", tfile] + [str(c) for c in cmd]
    out = open(log_path, "a") if log_path else subprocess.DEVNULL
    t0 = time.perf_counter()
    # OpenMP peers (pymeshlab's Poisson, PCL) spin-wait at their barriers by default: on
    # a machine shared with other jobs this made pymeshlab's Poisson 25x slower with 2
    # threads than with 1 (152 s vs 6 s on case d). Passive waiting is their best here.
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    p = subprocess.Popen(full, cwd=cwd, stdout=out, stderr=subprocess.PIPE, text=True,
                         start_new_session=True, env=env)
    try:
        _, err = p.communicate(timeout=timeout)
        status = "ok" if p.returncode == 0 else f"failed (exit {p.returncode})"
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        _, err = p.communicate()
        status = "timeout"
    wall = time.perf_counter() - t0
    peak = None
    try:
        with open(tfile) as f:
            last = f.read().strip().splitlines()[-1].split()
        wall, peak = float(last[0]), int(last[1])
    except (OSError, IndexError, ValueError):
        pass
    finally:
        if os.path.exists(tfile):
            os.remove(tfile)
    if log_path:
        out.close()
        with open(log_path, "a") as f:
            f.write(err or "")
    tail = " ".join((err or "").strip().splitlines()[-2:])[-300:]
    return status, wall, peak, tail


def check(cmd, **kw):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise SystemExit(f"error: {' '.join(map(str, cmd))}\n{r.stderr.strip()}")
    return r.stdout + r.stderr


# --------------------------------------------------------------------------- cases


def prepare(case, work, py):
    """Builds the case's inputs in work/<case>/ (reused when present): the scans to give
    rangefuse, the truth mesh, the peers' inputs, and the voxel rangefuse will use."""
    d = os.path.join(work, case)
    done = os.path.join(d, "case.json")
    if os.path.exists(done):
        with open(done) as f:
            return json.load(f)
    os.makedirs(d, exist_ok=True)
    rf = rf_bin()
    if case[0] in "abcfg" and not os.path.exists(ZIPPER):
        raise FileNotFoundError(f"{ZIPPER} not found (the shared data is not beside this checkout)")
    resolution = None
    if case == "a" or case in (f"g{r}" for r in RESOLUTIONS):
        if not os.path.exists(BUNNY_CONF):
            raise FileNotFoundError(f"{BUNNY_CONF} not found")
        scans, truth, threshold = BUNNY_CONF, ZIPPER, 2e-4
        if case != "a":
            resolution = int(case[1:])
    elif case in "bc":
        sim = os.path.join(work, "sim-bunny")
        if not os.path.exists(os.path.join(sim, "simulation.json")):
            # Diagonal of bun_zipper.ply's bounding box, for the 0.002 translation.
            diag = float(re.search(r"diagonal ([0-9.eE+-]+)", check([rf, "info", ZIPPER, "-q"])).group(1))
            check([rf, "simulate", ZIPPER, "-o", sim, "--views", "10", "--seed", "1",
                   "--width", "400", "--height", "300",
                   "--rotation", "0.2", "--translation", f"{0.002 * diag:.6g}", "-q"])
        scans = os.path.join(sim, "scans.conf" if case == "b" else "true_poses.conf")
        truth = os.path.join(sim, "truth.ply")
        # (b): the injected misalignment (0.4 mm per axis) dwarfs the noise (21 um).
        threshold = 5e-4 if case == "b" else 1e-4
    elif case == "f":
        sim = os.path.join(d, "sim")
        check([rf, "simulate", ZIPPER, "-o", sim, "--views", "10", "--seed", "1",
               "--width", "400", "--height", "300",
               "--noise-spread", str(NOISE_SPREAD), "--resolution-spread", str(RESOLUTION_SPREAD), "-q"])
        # At the true poses, so that the case isolates the spread; threshold as (c).
        scans, truth, threshold = os.path.join(sim, "true_poses.conf"), os.path.join(sim, "truth.ply"), 1e-4
    elif case == "d":
        check([py, os.path.join(HERE, "peer.py"), "planes", d])
        scans, truth, threshold = os.path.join(d, "planes.conf"), os.path.join(d, "truth.ply"), 0.0025
    elif case == "e":
        sim = os.path.join(d, "sim")
        obj = os.path.join(d, "cube.obj")
        check([py, os.path.join(HERE, "peer.py"), "cube", obj, "0.1"])
        check([rf, "simulate", obj, "-o", sim, "--views", "6", "--seed", "2",
               "--width", "320", "--height", "240", "-q"])
        scans, truth, threshold = os.path.join(sim, "true_poses.conf"), os.path.join(sim, "truth.ply"), 1e-4
    else:
        raise SystemExit(f"unknown case {case}")
    check([py, os.path.join(HERE, "peer.py"), "export", scans, d])
    info = check([rf, "info", scans, "-q"])
    # The union's spacing (the last `spacing` line, "median over range maps"), which is
    # the voxel `rangefuse reconstruct` uses by default; the first lines are per range map.
    voxel = float(re.findall(r"spacing\s+([0-9.eE+-]+)", info)[-1])
    with open(os.path.join(d, "meta.json")) as f:
        meta = json.load(f)
    spacing = voxel
    if resolution:
        # `--resolution R`: R cells along the longest side of the usable samples' bounds
        # (docs/design.md section 8); every sample of these scans has a normal and a
        # weight > 0, so those are the bounds of the exported union (0.1756 / 100 =
        # 0.001756, the voxel `rangefuse reconstruct --resolution 100` prints).
        voxel = meta["max_extent"] / resolution
    c = {"case": case, "dir": d, "scans": scans, "truth": truth, "threshold": threshold,
         "voxel": voxel, "spacing": spacing, "resolution": resolution, **meta}
    with open(done, "w") as f:
        json.dump(c, f, indent=1)
    return c


def matched(c):
    """Parameters of every peer matched to rangefuse's voxel v (= median sample spacing).
    Poisson's finest cell is scale 1.1 x largest extent / 2^depth; the dense marching-cubes
    grids of APSS/RIMLS and PCL span the largest extent in `resolution` cells."""
    v, ext = c["voxel"], c["max_extent"]
    depth = max(5, min(12, round(math.log2(1.1 * ext / v))))
    res = int(math.ceil(ext / v))
    return {"depth": depth, "poisson_cell": lambda d: 1.1 * ext / 2 ** d, "res": res,
            "mls_radius": 3.0 * v}


def jobs(c, tools, py):
    """(label, group, parameters text, steps, output) per method: each step is a command
    timed as its own process; PCL's last step converts its VTK output and is not timed."""
    d, v = c["dir"], c["voxel"]
    m = matched(c)
    peer = [py, os.path.join(HERE, "peer.py")]
    cloud, ranges, pcd = (os.path.join(d, f) for f in ("cloud.ply", "ranges.ply", "cloud.pcd"))
    out = os.path.join(d, "out")
    os.makedirs(out, exist_ok=True)
    cell = m["poisson_cell"]
    res = m["res"]
    J = []
    configs = RANGEFUSE_CONFIGS
    if c.get("resolution"):
        configs = [(f"rangefuse --resolution {c['resolution']}", ["--resolution", str(c["resolution"])])]
    for i, (label, extra) in enumerate(configs):
        o = os.path.join(out, f"rangefuse{i}.ply")
        vtext = f"voxel {v:.3g}" + ("" if c.get("resolution") else " (default)")
        J.append((label, "rangefuse", f"{vtext}{' ' + ' '.join(extra) if extra else ''}",
                  [[rf_bin(), "reconstruct", c["scans"], "-o", o, "-q"] + extra], o))

    def pml(name, filt, params, src, text):
        o = os.path.join(out, f"{name}.ply")
        J.append((name, "pymeshlab", text, [peer + ["pymeshlab", filt, src, o] + params], o))

    # Fixed depths 8 and 10 (what a practitioner picks), or at a `--resolution` (g) the
    # depth matched to the voxel.
    for dd in ((m["depth"],) if c.get("resolution") else (8, 10)):
        pml(f"poisson{dd}", "generate_surface_reconstruction_screened_poisson", [f"depth={dd}"], cloud,
            f"pymeshlab screened Poisson depth {dd} (cell {cell(dd) / v:.2f} v)")
    pml("apss", "generate_marching_cubes_apss", [f"resolution={res}"], cloud,
        f"pymeshlab MC APSS resolution {res} (cell ~v), filterscale 2")
    pml("rimls", "generate_marching_cubes_rimls", [f"resolution={res}"], cloud,
        f"pymeshlab MC RIMLS resolution {res} (cell ~v), filterscale 2, sigmaN 0.75")
    pml("vcg", "generate_surface_reconstruction_vcg", [f"voxsize=abs:{v:.6g}"], ranges,
        f"pymeshlab VCG voxsize {v:.3g} (= v), triangulated range maps")
    if not c.get("resolution"):
        pml("bpa", "generate_surface_reconstruction_ball_pivoting", ["ballradius=pct:0"], cloud,
            "pymeshlab ball pivoting, automatic radius")
    o = os.path.join(out, "o3d-poisson.ply")
    J.append(("o3d-poisson", "open3d", f"Open3D Poisson depth {m['depth']} (cell {cell(m['depth']) / v:.2f} v)",
              [peer + ["open3d-poisson", cloud, o, m["depth"]]], o))
    R = m["mls_radius"]
    o = os.path.join(out, "pcl-mls.ply")
    J.append(("pcl-mls", "pcl",
              f"pcl_mls_smoothing radius {R:.3g} (3 v), order 2; normals re-oriented to the nearest input "
              f"normal; pcl_marching_cubes_reconstruction Hoppe grid {res} (cell ~v)",
              [["pcl_mls_smoothing", pcd, os.path.join(out, "mls.pcd"), "-radius", f"{R:.6g}",
                "-sqr_gauss_param", f"{R * R:.6g}", "-polynomial_order", "2"],
               peer + ["reorient", os.path.join(out, "mls.pcd"), pcd, os.path.join(out, "mls_o.pcd")],
               ["pcl_marching_cubes_reconstruction", os.path.join(out, "mls_o.pcd"),
                os.path.join(out, "pcl-mls.vtk"), "-grid_res", str(res), "-hoppe", "1"],
               ["pcl_vtk2ply", os.path.join(out, "pcl-mls.vtk"), o]], o))
    o = os.path.join(out, "pcl-poisson.ply")
    J.append(("pcl-poisson", "pcl", f"pcl_poisson_reconstruction depth {m['depth']} (cell {cell(m['depth']) / v:.2f} v)",
              [["pcl_poisson_reconstruction", pcd, os.path.join(out, "pcl-poisson.vtk"), "-depth", str(m["depth"])],
               ["pcl_vtk2ply", os.path.join(out, "pcl-poisson.vtk"), o]], o))
    if tools:
        # A Poisson row at a matched depth (g) counts as poisson8 / poisson10 for --tools.
        J = [j for j in J if j[0] in tools or j[1] in tools
             or (c.get("resolution") and j[1] == "pymeshlab" and j[0].startswith("poisson")
                 and tools & {"poisson8", "poisson10"})]
    return J


def run_job(job, c, timeout, have_pcl):
    label, group, text, steps, out = job
    r = {"method": label, "group": group, "parameters": text}
    if group == "pcl" and not have_pcl:
        r["status"] = "skipped: pcl-tools not installed"
        return r
    if os.path.exists(out):
        os.remove(out)
    wall, peak, core = 0.0, 0, None
    logs = os.path.join(c["dir"], "out", label.replace(" ", "_") + ".log")
    open(logs, "w").close()  # every step of the method appends its output here
    for k, cmd in enumerate(steps):
        untimed = group == "pcl" and k == len(steps) - 1
        left = max(1.0, timeout - wall)
        status, w, p, tail = run_timed(cmd, left, cwd=os.path.join(c["dir"], "out"), log_path=logs)
        if not untimed:
            wall += w
            peak = max(peak, p or 0)
        if status != "ok":
            r["status"] = f"timeout (> {timeout:.0f} s)" if status == "timeout" else f"{status}: {tail}"
            r["time_s"], r["peak_mib"] = wall, peak / 1024
            return r
    r["time_s"], r["peak_mib"] = wall, peak / 1024
    if not os.path.exists(out):
        r["status"] = f"failed: no mesh written (see {os.path.relpath(logs, REPO)})"
        return r
    side = out + ".json"
    if os.path.exists(side):
        with open(side) as f:
            r.update(json.load(f))
    # --vertices: measured from the vertices too, as the recorded tables were.
    base = [rf_bin(), "compare", out, c["truth"], "--vertices", "--json", "-q", "--threshold", str(c["threshold"])]
    cmp = subprocess.run(base, capture_output=True, text=True)
    if cmp.returncode != 0:
        r["status"] = f"compare failed: {cmp.stderr.strip()[-200:]}"
        return r
    r["status"] = "ok"
    r["compare"] = json.loads(cmp.stdout)
    if group == "rangefuse":
        # Did the registration move the range maps? (`--align auto` decides; the
        # "registration refined" line is on stdout even with -q.)
        with open(logs) as f:
            r["registered"] = "registration refined" in f.read()
        # Gauge-free score of every rangefuse mesh: moved rigidly onto the truth first. A
        # registered result's frame is the one of the range map held fixed; the peers
        # keep the input frame and are scored plain only.
        rig = subprocess.run(base + ["--rigid"], capture_output=True, text=True)
        if rig.returncode == 0:
            r["compare_rigid"] = json.loads(rig.stdout)
    return r


def score(r):
    """The score a row is ranked by: the gauge-free one for a registered result, the plain
    one otherwise (issue 21)."""
    return r["compare_rigid"] if r.get("registered") and "compare_rigid" in r else r["compare"]


# ------------------------------------------------------------------------- reports


def unit(c):
    """(scale, name) of the distance unit of a case: the power of 1000 that puts the
    median sample spacing between 1 and 1000 (micrometres for the bunny, which is in metres)."""
    e = 0
    while c.get("spacing", c["voxel"]) * 10 ** e < 1.0 and e < 12:
        e += 3
    return 10 ** e, {0: "1", 3: "1e-3", 6: "1e-6 (um for metres)"}.get(e, f"1e-{e}")


def fmt(x, scale):
    if x is None:
        return "-"
    y = x * scale
    if y == 0:
        return "0"
    if y < 0.01:
        return "<0.01"
    return f"{y:.2f}" if y < 10 else f"{y:.1f}" if y < 100 else f"{y:.0f}"


def table(c, rows):
    v = c["voxel"]
    sc = unit(c)[0]
    lines = [
        f"### Case ({c['case']}): {CASES[c['case']]}",
        "",
        f"{c['samples']:,} samples in {c['range_maps']} range maps; rangefuse's voxel v = {v:.4g} "
        + (f"(largest extent / {c['resolution']}, {v / c['spacing']:.2f} x the median sample spacing {c['spacing']:.4g})"
           if c.get("resolution") else "(median sample spacing)") + f"; largest extent {c['max_extent']:.4g}; F-score threshold "
        f"{c['threshold']:.3g}. Distances (accuracy = mesh to truth, completeness = truth to mesh, "
        f"Chamfer = mean of their means) in units of {unit(c)[1]}.",
        "",
        "Rows marked *registered* had their poses refined (`--align auto` decided so, or `--align on`); "
        "the gauge-free columns score rangefuse's meshes after a rigid fit onto the truth (`rangefuse "
        "compare --rigid`), the peers keep the input frame and are scored plain only. Registered rows "
        "are ranked by the gauge-free figures, the others by the plain ones.",
        "",
        "| method | parameters | time s | peak MiB | acc. med / 95th | compl. med / 95th | Chamfer | "
        "gauge-free acc. med / Chamfer | normal cons. | F-score | triangles | components | boundary loops | "
        "non-manifold vertices / edges |",
        "|---|---|---:|---:|---|---|---:|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        t = "-" if r.get("time_s") is None else f"{r['time_s']:.1f}"
        mem = "-" if not r.get("peak_mib") else f"{r['peak_mib']:.0f}"
        if r["status"] != "ok":
            lines.append(f"| {r['method']} | {r['parameters']} | {t} | {mem} | **{r['status']}** "
                         "| | | | | | | | | |")
            continue
        k = r["compare"]
        a, b, topo = k["accuracy"], k["completeness"], k["topology"]
        extra = f" ({r['nonfinite_removed']} NaN vertices removed)" if r.get("nonfinite_removed") else ""
        if r.get("registered"):
            extra += " *registered*"
        g = r.get("compare_rigid")
        gf = f"{fmt(g['accuracy']['median'], sc)} / {fmt(g['chamfer'], sc)}" if g else ""
        lines.append(
            f"| {r['method']} | {r['parameters']}{extra} | {t} | {mem} | {fmt(a['median'], sc)} / {fmt(a['p95'], sc)} | "
            f"{fmt(b['median'], sc)} / {fmt(b['p95'], sc)} | {fmt(k['chamfer'], sc)} | {gf} | {k['normal_consistency']:.4f} | "
            f"{k['fscore']['fscore']:.4f} | {topo['faces']:,} | {topo['components']:,} | {topo['boundary_loops']:,} | "
            f"{topo['non_manifold_vertices']:,} / {topo['non_manifold_edges']:,} |")
    ok = [r for r in rows if r["status"] == "ok"]
    if ok:
        bc = min(ok, key=lambda r: score(r)["chamfer"])
        ba = min(ok, key=lambda r: score(r)["accuracy"]["median"])
        lines += ["", f"Best Chamfer: {bc['method']} ({fmt(score(bc)['chamfer'], sc)}); best accuracy median: "
                      f"{ba['method']} ({fmt(score(ba)['accuracy']['median'], sc)}) (gauge-free figures for registered rows)."]
    return "\n".join(lines)


def versions(py):
    v = {}
    out = subprocess.run([py, "-m", "pip", "list", "--format=json", "--disable-pip-version-check"],
                         capture_output=True, text=True).stdout
    try:
        for p in json.loads(out):
            if p["name"].lower() in ("pymeshlab", "open3d", "numpy", "scipy", "rangefuse"):
                v[p["name"].lower()] = p["version"]
    except json.JSONDecodeError:
        pass
    pcl = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "pcl-tools"], capture_output=True, text=True)
    v["pcl-tools"] = pcl.stdout.strip() if pcl.returncode == 0 and pcl.stdout.strip() else "not installed"
    rc = subprocess.run(["rustc", "--version"], capture_output=True, text=True)
    v["rustc"] = rc.stdout.strip()
    return v


def machine():
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
        with open("/proc/meminfo") as f:
            mem = int(f.readline().split()[1]) / 1048576
    except OSError:
        mem = 0
    return f"{cpu}, {os.cpu_count()} cores, {mem:.1f} GiB, {platform.system()} {platform.release()}"


def loadavg():
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default="a,b,c,d,e,f," + ",".join(f"g{r}" for r in RESOLUTIONS))
    ap.add_argument("--tools", default="", help="names or groups (rangefuse, pymeshlab, open3d, pcl, poisson8, ...)")
    ap.add_argument("--timeout", type=float, default=120.0, help="per method and case, seconds")
    ap.add_argument("--work", default=os.path.join(REPO, "out", "peers"))
    ap.add_argument("--save", action="store_true", help="also write bench/results/peers.md/.json")
    a = ap.parse_args()
    py = sys.executable
    tools = set(t for t in a.tools.split(",") if t)
    known = {"rangefuse", "pymeshlab", "open3d", "pcl"} | {n for n, _ in PEERS}
    if tools - known:
        raise SystemExit(f"unknown tools {sorted(tools - known)}; known: {sorted(known)}")
    have_pcl = shutil.which("pcl_mls_smoothing") is not None
    os.makedirs(a.work, exist_ok=True)
    start = time.time()
    load0 = loadavg()
    def report():
        total = time.time() - start
        load1 = loadavg()
        now = datetime.datetime.now(datetime.timezone.utc)
        ver = versions(py)
        cmd = "bash bench/peers/run.sh " + " ".join(sys.argv[1:])
        head = [
            "# Side-by-side benchmark: rangefuse and its peers",
            "",
            f"- date: {now:%Y-%m-%d %H:%M} UTC",
            f"- machine: {machine()}",
            f"- versions: " + ", ".join(f"{k} {v}" for k, v in ver.items()),
            f"- commit: {subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=REPO, capture_output=True, text=True).stdout.strip()}",
            f"- command: `{cmd.strip()}`",
            f"- load average (1, 5, 15 min) before: {load0}, after: {load1}; total {total / 60:.1f} min",
            f"- per-method time limit {a.timeout:.0f} s",
            "",
            "Every method runs as its own process (`/usr/bin/time`: wall time and peak resident memory of that "
            "process, including reading its input and writing its mesh). PCL's time is the sum of its steps "
            "(MLS, normal re-orientation, marching cubes), its memory the largest step; its VTK-to-PLY "
            "conversion is not counted. The peers that take one cloud read the union of the aligned range "
            "maps with the normals rangefuse uses (exported by `rangefuse.load`); VCG reads the range grids "
            "triangulated in world space (edges longer than 4x the median grid edge dropped) as one mesh. "
            "Scores: `rangefuse compare --json` against the ground truth (200,000 area-uniform samples "
            "plus the vertices each way, exact point-to-triangle distances).",
            "",
        ]
        body = []
        for c in cases:
            if "skipped" in c:
                body += [f"### Case ({c['case']}): SKIPPED", "", c["skipped"], ""]
        for c, rows in results:
            body += [table(c, rows), ""]
        text = "\n".join(head + body)
        with open(os.path.join(a.work, "results.md"), "w") as f:
            f.write(text)
        data = {"date": now.isoformat(), "machine": machine(), "versions": ver, "command": cmd.strip(),
                "loadavg_before": load0, "loadavg_after": load1, "total_s": total,
                "cases": [{**{k: v for k, v in c.items()}, "rows": rows} for c, rows in results]}
        with open(os.path.join(a.work, "results.json"), "w") as f:
            json.dump(data, f, indent=1)
        return text, now

    cases, results = [], []
    for case in a.cases.split(","):
        try:
            log(f"case {case}: preparing")
            c = prepare(case, a.work, py)
        except (FileNotFoundError, SystemExit) as e:
            log(f"case {case}: SKIPPED: {e}")
            cases.append({"case": case, "skipped": str(e)})
            continue
        rows = []
        for job in jobs(c, tools, py):
            log(f"case {case}: {job[0]} ...")
            r = run_job(job, c, a.timeout, have_pcl)
            k = r.get("compare")
            log(f"case {case}: {job[0]}: {r['status']}, {r.get('time_s', 0):.1f} s"
                + (f", Chamfer {k['chamfer']:.4g}" if k else ""))
            rows.append(r)
        cases.append(c)
        results.append((c, rows))
        report()  # partial results survive an interrupted run
    text, now = report()
    if a.save:
        # The latest run (its date is inside); earlier runs are in the file's git history.
        stem = os.path.join(REPO, "bench", "results", "peers")
        shutil.copy(os.path.join(a.work, "results.md"), stem + ".md")
        shutil.copy(os.path.join(a.work, "results.json"), stem + ".json")
        log(f"wrote {stem}.md and .json")
    print(text)


if __name__ == "__main__":
    main()
