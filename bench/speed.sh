#!/usr/bin/env bash
# Speed of rangefuse's whole default reconstruction side by side with pymeshlab's
# screened Poisson depth 8 on the same samples and normals (issue 20), on this machine.
#
#   bash bench/speed.sh                        # every case, 3 runs each, report on stdout
#   bash bench/speed.sh --save                 # also bench/results/speed-<UTC date>.md
#   bash bench/speed.sh --runs 1 --cases bunny # quick
#
# Cases (--cases, comma list):
#   bunny   data/bunny/bun.conf (in the repository)
#   buddha  $RANGEFUSE_BUDDHA_CONF, else data/happy/happy5.conf (bundled), else
#           ../shared/data/stanford-happy-stand-range/happy5.conf
#           beside the repository (or beside the main checkout of a git worktree);
#           skipped with a message when absent
#   sim2m   `rangefuse simulate` of Stanford's bun_zipper.ply (found like the buddha, or
#           $RANGEFUSE_ZIPPER), 20 views of 970 x 728, seed 1: about 2M samples; with no
#           bun_zipper.ply, of a torus mesh this script writes. Cached in the work folder.
#
# For each case: the peers' cloud (the aligned samples with the normals rangefuse
# uses) is exported once with `bench/peers/peer.py export` (the rangefuse Python
# package); then `rangefuse reconstruct` (release build, default options, all cores)
# and pymeshlab's screened Poisson (depth 8, PEERS.md's parameters, threads = nproc,
# OMP_WAIT_POLICY=PASSIVE) run alternately, --runs times each (A B A B ...), each as
# its own process under `/usr/bin/time -v` (wall time, peak RSS); then rangefuse once
# with --threads 1. Work files go to out/speed/ (--work DIR).
#
# Needs bash, python3 (3.9+), cargo, /usr/bin/time. Sets up bench/.venv-peers
# (pymeshlab, numpy, the rangefuse Python package), as bench/peers/run.sh does.
set -euo pipefail
cd "$(dirname "$0")/.."

for tool in cargo python3 /usr/bin/time git; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "error: $tool not found" >&2
    exit 1
  fi
done

source bench/peers/venv.sh "pymeshlab>=2023.12" numpy
cargo build --release --quiet -p rangefuse-cli

exec "$peers_python" - "$@" <<'PY'
"""Driver of bench/speed.sh (stdlib only; run by the peers' virtualenv python)."""

import argparse
import datetime
import json
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import time

REPO = os.getcwd()
PEER = os.path.join(REPO, "bench", "peers", "peer.py")
PY = sys.executable
RF = os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target")), "release", "rangefuse")
NPROC = os.cpu_count() or 1
POISSON_FILTER = "generate_surface_reconstruction_screened_poisson"
# PEERS.md: depth 8 and pymeshlab's defaults (fullDepth 5, samplesPerNode 1.5,
# pointWeight 4, scale 1.1); threads written out (its default is the core count).
POISSON_PARAMS = ["depth=8", "fulldepth=5", "samplespernode=1.5", "pointweight=4",
                  "scale=1.1", f"threads={NPROC}"]
SIM_VIEWS, SIM_W, SIM_H, SIM_SEED = 20, 970, 728, 1


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def shared_roots():
    """Folders where ../shared/data may be: beside the repository, and beside the main
    checkout when this is a git worktree."""
    roots = [os.path.join(os.path.dirname(REPO), "shared", "data")]
    try:
        common = subprocess.run(["git", "rev-parse", "--path-format=absolute", "--git-common-dir"],
                                capture_output=True, text=True, check=True).stdout.strip()
        main = os.path.dirname(common)
        r = os.path.join(os.path.dirname(main), "shared", "data")
        if r not in roots:
            roots.append(r)
    except (subprocess.CalledProcessError, OSError):
        pass
    return roots


def find_shared(env, rel, bundled):
    """$env when set (it must exist), else the repository's own copy `bundled`, else the
    first `<root>/rel` that exists."""
    if os.environ.get(env):
        p = os.environ[env]
        if not os.path.exists(p):
            raise FileNotFoundError(f"{env}={p}: no such file")
        return p
    tried = [os.path.join(REPO, bundled)] + [os.path.join(r, rel) for r in shared_roots()]
    for p in tried:
        if os.path.exists(p):
            return p
    raise FileNotFoundError(f"not found: {' or '.join(tried)} (set {env})")


def sh(cmd, **kw):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise SystemExit(f"error: {' '.join(map(str, cmd))}\n{r.stderr.strip()[-2000:]}")
    return r.stdout + r.stderr


def loadavg():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def torus_obj(path, R=0.06, r=0.025, nu=400, nv=200):
    """A torus mesh (nu x nv quads as triangles), for sim2m when bun_zipper.ply is absent."""
    with open(path, "w") as f:
        for i in range(nu):
            u = 2 * math.pi * i / nu
            for j in range(nv):
                v = 2 * math.pi * j / nv
                f.write(f"v {(R + r * math.cos(v)) * math.cos(u):.7g} {(R + r * math.cos(v)) * math.sin(u):.7g} "
                        f"{r * math.sin(v):.7g}\n")
        for i in range(nu):
            for j in range(nv):
                a, b = i * nv + j, ((i + 1) % nu) * nv + j
                c, d = i * nv + (j + 1) % nv, ((i + 1) % nu) * nv + (j + 1) % nv
                f.write(f"f {a + 1} {b + 1} {d + 1}\nf {a + 1} {d + 1} {c + 1}\n")


# ------------------------------------------------------------------------ cases


def case_input(case, work):
    """(scans to reconstruct, description); raises FileNotFoundError to skip."""
    if case == "bunny":
        p = os.path.join(REPO, "data", "bunny", "bun.conf")
        if not os.path.exists(p):
            raise FileNotFoundError(f"{p} not found")
        return p, "the 10 Stanford bunny range scans, `data/bunny/bun.conf`"
    if case == "buddha":
        p = find_shared("RANGEFUSE_BUDDHA_CONF", os.path.join("stanford-happy-stand-range", "happy5.conf"),
                        os.path.join("data", "happy", "happy5.conf"))
        return p, f"Stanford happy buddha range scans, `{p}`"
    if case == "sim2m":
        d = os.path.join(work, "sim2m", "sim")
        try:
            mesh = find_shared("RANGEFUSE_ZIPPER", os.path.join("stanford-bunny-zipper-reconstruction", "bun_zipper.ply"),
                               os.path.join("data", "bunny", "reconstruction", "bun_zipper.ply"))
            what = f"`{mesh}`"
        except FileNotFoundError:
            mesh = os.path.join(work, "sim2m", "torus.obj")
            what = "a torus (R 0.06, r 0.025) written by the script (bun_zipper.ply not found)"
        if not os.path.exists(os.path.join(d, "simulation.json")):
            os.makedirs(os.path.dirname(d), exist_ok=True)
            if mesh.endswith("torus.obj"):
                torus_obj(mesh)
            log(f"sim2m: simulating {mesh} ...")
            sh([RF, "simulate", mesh, "-o", d, "--views", SIM_VIEWS, "--width", SIM_W, "--height", SIM_H,
                "--seed", SIM_SEED, "-q"])
        with open(os.path.join(d, "simulation.json")) as f:
            n = json.load(f)["samples"]
        return (os.path.join(d, "scans.conf"),
                f"`rangefuse simulate` of {what}, {SIM_VIEWS} views of {SIM_W} x {SIM_H}, seed {SIM_SEED}, "
                f"default noise and misalignment, registered poses (`scans.conf`): {n:,} samples")
    raise SystemExit(f"unknown case {case} (bunny, buddha, sim2m)")


def export(scans, d):
    """The peers' cloud.ply through `peer.py export` (once; reused when present)."""
    if os.path.exists(os.path.join(d, "cloud.ply")) and os.path.exists(os.path.join(d, "meta.json")):
        log(f"  cloud: reusing {d}/cloud.ply")
    else:
        log(f"  cloud: exporting with peer.py export ...")
        t = time.perf_counter()
        sh([PY, PEER, "export", scans, d])
        log(f"  cloud: {time.perf_counter() - t:.1f} s")
    with open(os.path.join(d, "meta.json")) as f:
        return json.load(f)


# ------------------------------------------------------------------------- runs


def cpu_busy():
    """Seconds of CPU time the whole machine has spent busy (all but idle and iowait)."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    return (sum(v) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")


def timed(cmd, out_dir, name, env=None):
    """Runs cmd under /usr/bin/time -v as its own process; returns (wall s, peak MiB,
    program output, exit status, share of the machine's CPU that other processes used
    meanwhile)."""
    tfile = os.path.join(out_dir, f"{name}.time")
    full = ["/usr/bin/time", "-v", "-o", tfile] + [str(c) for c in cmd]
    b0 = cpu_busy()
    r = subprocess.run(full, capture_output=True, text=True, cwd=out_dir,
                       env=dict(os.environ, **(env or {})))
    busy = cpu_busy() - b0
    with open(os.path.join(out_dir, f"{name}.log"), "w") as f:
        f.write(" ".join(full) + "\n" + r.stdout + r.stderr)
    with open(tfile) as f:
        t = f.read()
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", t)
    parts = [float(x) for x in m.group(1).split(":")]
    wall = sum(p * 60 ** (len(parts) - 1 - i) for i, p in enumerate(parts))
    peak = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
    own = sum(float(re.search(rf"{k} time \(seconds\): ([0-9.]+)", t).group(1)) for k in ("User", "System"))
    other = max(0.0, busy - own) / (NPROC * max(wall, 1e-3))
    return wall, peak, r.stdout + r.stderr, r.returncode, other


def num(s):
    return int(s.replace(",", ""))


def parse_rangefuse(text):
    """Stage seconds, rangefuse's own peak memory and the field's work from its output."""
    stages = {}
    table = text[text.find("\nstage "):] if "\nstage " in text else ""
    for m in re.finditer(r"^([a-z][a-z ]*?)\s{2,}([0-9.]+)\s*$", table, re.M):
        name = m.group(1)
        # A stage named twice (rangefuse before the weights were handed on after a
        # refinement computed them again at the new poses).
        if name in stages:
            name += " (again)"
        stages[name] = float(m.group(2))
    r = {"stages": stages}
    m = re.search(r"^registration: (.*)$", text, re.M)
    r["registration"] = m.group(1) if m else None
    m = re.search(r"peak memory (\d+) MiB", text)
    r["own_peak_mib"] = int(m.group(1)) if m else None
    m = re.search(r"([\d,]+) bricks, ([\d,]+) cells, ([\d,]+) corners \(([\d,]+) undefined\)", text)
    if m:
        r.update(bricks=num(m.group(1)), cells=num(m.group(2)), corners=num(m.group(3)),
                 undefined=num(m.group(4)))
    m = re.search(r"field work: ([\d,]+) kernel evaluations in ([\d,]+) sums \(([0-9.]+) ns each per thread on (\d+) threads?\), "
                  r"([\d,]+) selections testing ([\d,]+), ([\d,]+) tree queries", text)
    if m:
        r.update(kernel_evaluations=num(m.group(1)), sums=num(m.group(2)), ns_per_eval=float(m.group(3)),
                 threads=int(m.group(4)), selections=num(m.group(5)), selection_tests=num(m.group(6)),
                 tree_queries=num(m.group(7)))
    m = re.search(r"([\d,]+) vertices, ([\d,]+) triangles from ([\d,]+) samples", text)
    if m:
        r.update(vertices=num(m.group(1)), triangles=num(m.group(2)), samples=num(m.group(3)))
    return r


def run_case(case, work, runs):
    scans, desc = case_input(case, work)
    d = os.path.join(work, case)
    out = os.path.join(d, "out")
    os.makedirs(out, exist_ok=True)
    meta = export(scans, d)
    cloud = os.path.join(d, "cloud.ply")
    res = {"case": case, "description": desc, "scans": scans, "samples": meta["samples"],
           "range_maps": meta["range_maps"], "load_before": loadavg(), "rf": [], "po": []}
    rf_cmd = [RF, "reconstruct", scans, "-o", os.path.join(out, "rangefuse.ply")]
    po_cmd = [PY, PEER, "pymeshlab", POISSON_FILTER, cloud, os.path.join(out, "poisson8.ply")] + POISSON_PARAMS
    res["rf_cmd"] = " ".join(map(str, rf_cmd))
    res["po_cmd"] = " ".join(map(str, po_cmd))
    for i in range(runs):
        wall, peak, text, rc, other = timed(rf_cmd, out, f"rangefuse-{i}")
        if rc != 0:
            raise SystemExit(f"{case}: rangefuse failed (exit {rc}):\n{text[-2000:]}")
        r = parse_rangefuse(text)
        r.update(wall=wall, peak_mib=peak, load=loadavg(), other=other)
        res["rf"].append(r)
        log(f"  run {i + 1}/{runs}: rangefuse {wall:.2f} s, {peak:.0f} MiB, other processes {100 * other:.0f}% of the CPU")
        wall, peak, text, rc, other = timed(po_cmd, out, f"poisson8-{i}", env={"OMP_WAIT_POLICY": "PASSIVE"})
        if rc != 0:
            raise SystemExit(f"{case}: pymeshlab failed (exit {rc}):\n{text[-2000:]}")
        with open(os.path.join(out, "poisson8.ply.json")) as f:
            note = json.load(f)
        res["po"].append({"wall": wall, "peak_mib": peak, "load_s": note["load_s"], "core_s": note["core_s"],
                          "load": loadavg(), "other": other})
        log(f"  run {i + 1}/{runs}: poisson8 {wall:.2f} s (filter {note['core_s']:.2f} s), {peak:.0f} MiB, "
            f"other processes {100 * other:.0f}% of the CPU")
    wall, peak, text, rc, other = timed([RF, "reconstruct", scans, "-o", os.path.join(out, "rangefuse-t1.ply"),
                                  "--threads", "1"], out, "rangefuse-t1")
    if rc != 0:
        raise SystemExit(f"{case}: rangefuse --threads 1 failed (exit {rc}):\n{text[-2000:]}")
    r = parse_rangefuse(text)
    r.update(wall=wall, peak_mib=peak, other=other)
    res["t1"] = r
    log(f"  rangefuse --threads 1: {wall:.2f} s, field {r['stages'].get('field', float('nan')):.2f} s")
    res["load_after"] = loadavg()
    return res


# ----------------------------------------------------------------------- report


def med(xs):
    return statistics.median(xs)


def fmt_list(xs, f="{:.2f}"):
    return ", ".join(f.format(x) for x in xs)


def report_case(res):
    L = []
    rf, po, t1 = res["rf"], res["po"], res["t1"]
    n = len(rf)
    L.append(f"### {res['case']}: {res['samples']:,} samples, {res['range_maps']} range maps")
    L.append("")
    L.append(f"{res['description']}. Load average before {res['load_before']}, after {res['load_after']}.")
    L.append("")
    L.append(f"- rangefuse: `{res['rf_cmd']}`")
    L.append(f"- Poisson: `OMP_WAIT_POLICY=PASSIVE {res['po_cmd']}`")
    L.append("")
    L.append(f"rangefuse stages (seconds, from its stage table; median of {n}, then each run):")
    L.append("")
    L.append("| stage | median | runs |")
    L.append("|---|---:|---|")
    names = [s for s in rf[0]["stages"] if all(s in r["stages"] for r in rf)]
    for s in names:
        v = [r["stages"][s] for r in rf]
        L.append(f"| {s} | {med(v):.3f} | {fmt_list(v, '{:.3f}')} |")
    L.append("")
    if rf[0].get("registration"):
        reg = [k for k in names if k in ("alignment check", "align weights", "align", "weights (again)")]
        rest = [r["stages"]["total"] - sum(r["stages"][k] for k in reg) for r in rf]
        L.append(f"Registration step (`--align auto`, the default): {rf[0]['registration']}. "
                 f"Its stages ({', '.join(reg) or 'none'}) take {med([sum(r['stages'][k] for k in reg) for r in rf]):.3f} s "
                 f"(median); the rest of the total {med(rest):.3f} s, "
                 f"{med([a / b['wall'] for a, b in zip(rest, po)]):.2f}x Poisson's wall time.")
        L.append("")
    L.append("Whole processes (`/usr/bin/time -v`: wall seconds, peak RSS MiB), in the order run:")
    L.append("")
    L.append("| pair | rangefuse wall | Poisson wall | rangefuse / Poisson | Poisson filter alone | rangefuse total / Poisson filter | rangefuse peak | Poisson peak | other CPU during rangefuse / Poisson | load after pair |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---|---|")
    ratios = [a["wall"] / b["wall"] for a, b in zip(rf, po)]
    ratios_core = [a["stages"]["total"] / b["core_s"] for a, b in zip(rf, po)]
    for i, (a, b) in enumerate(zip(rf, po)):
        L.append(f"| {i + 1} | {a['wall']:.2f} | {b['wall']:.2f} | {ratios[i]:.2f} | {b['core_s']:.2f} | "
                 f"{ratios_core[i]:.2f} | {a['peak_mib']:.0f} | {b['peak_mib']:.0f} | "
                 f"{100 * a['other']:.0f}% / {100 * b['other']:.0f}% | {b['load']} |")
    L.append(f"| **median** | **{med([a['wall'] for a in rf]):.2f}** | **{med([b['wall'] for b in po]):.2f}** | "
             f"**{med(ratios):.2f}** | {med([b['core_s'] for b in po]):.2f} | {med(ratios_core):.2f} | "
             f"{med([a['peak_mib'] for a in rf]):.0f} | {med([b['peak_mib'] for b in po]):.0f} | | |")
    L.append("")
    L.append(f"rangefuse's own `peak memory` line: {fmt_list([r['own_peak_mib'] or 0 for r in rf], '{:.0f}')} MiB. "
             f"Poisson's reading of cloud.ply inside its process: {fmt_list([b['load_s'] for b in po])} s.")
    L.append("")
    a = rf[0]
    if "kernel_evaluations" in a:
        L.append("Work counted by rangefuse's field (the same in every run):")
        L.append("")
        L.append(f"- output: {a.get('vertices', 0):,} vertices, {a.get('triangles', 0):,} triangles")
        L.append(f"- grid: {a['bricks']:,} bricks, {a['cells']:,} cells, {a['corners']:,} corners "
                 f"({a['undefined']:,} undefined)")
        L.append(f"- {a['kernel_evaluations']:,} kernel evaluations in {a['sums']:,} sums; "
                 f"{a['selections']:,} selections testing {a['selection_tests']:,}; {a['tree_queries']:,} tree queries")
        L.append(f"- ns per kernel evaluation per thread on {a['threads']} threads: "
                 f"{fmt_list([r['ns_per_eval'] for r in rf], '{:.1f}')} (median {med([r['ns_per_eval'] for r in rf]):.1f}); "
                 f"on 1 thread: {t1.get('ns_per_eval', float('nan')):.1f}")
        L.append("")
    f1, fd = t1["stages"].get("field"), med([r["stages"]["field"] for r in rf])
    L.append(f"`--threads 1` (one run, after the pairs): field {f1:.3f} s against {fd:.3f} s (median, "
             f"{rf[0].get('threads', NPROC)} threads): speed-up {f1 / fd:.2f}; total {t1['stages']['total']:.3f} s "
             f"against {med([r['stages']['total'] for r in rf]):.3f} s; wall {t1['wall']:.2f} s, peak {t1['peak_mib']:.0f} MiB; "
             f"other processes used {100 * t1['other']:.0f}% of the CPU meanwhile.")
    L.append("")
    return L, med(ratios)


def main():
    ap = argparse.ArgumentParser(prog="bench/speed.sh")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--cases", default="bunny,buddha,sim2m")
    ap.add_argument("--work", default=os.path.join(REPO, "out", "speed"))
    ap.add_argument("--save", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    now = datetime.datetime.now(datetime.timezone.utc)
    commit = sh(["git", "rev-parse", "--short", "HEAD"]).strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--", "crates"], capture_output=True, text=True).stdout.strip()
    pml = sh([PY, "-m", "pip", "show", "pymeshlab"])
    pml_version = re.search(r"Version: (\S+)", pml).group(1)
    header = [
        f"# Speed: rangefuse against pymeshlab screened Poisson depth 8, {now:%Y-%m-%d}",
        "",
        f"- date: {now:%Y-%m-%d %H:%M} UTC",
        f"- machine: {cpu_model()}, nproc {NPROC}, {platform.system()} {platform.release()}",
        f"- commit: {commit}{' (crates/ has uncommitted changes)' if dirty else ''}",
        f"- {sh(['rustc', '--version']).strip()}; pymeshlab {pml_version}; Python {platform.python_version()}",
        f"- command: `bash bench/speed.sh {' '.join(sys.argv[1:])}`",
        f"- load average before: {loadavg()}",
        "",
        "The peers' cloud is written once per case by `bench/peers/peer.py export` (the rangefuse Python "
        "package's `rangefuse.load`: the aligned samples with the normals rangefuse estimates). rangefuse's "
        "wall time includes loading, normals and weights; Poisson's includes reading cloud.ply (normals given) "
        "and writing its mesh. The ratio is per pair (rangefuse then Poisson, one after the other). "
        "\"other CPU\" is the share of the machine's CPU time that other processes used during the run "
        "(from /proc/stat, minus the run's own user + system time): on a shared machine, trust runs near 0%.",
        "",
    ]
    body, summary = [], []
    for case in a.cases.split(","):
        log(f"case {case}:")
        try:
            res = run_case(case, a.work, a.runs)
        except FileNotFoundError as e:
            log(f"case {case}: SKIPPED: {e}")
            body += [f"### {case}: SKIPPED", "", str(e), ""]
            summary.append(f"| {case} | skipped | | | | | |")
            continue
        L, r = report_case(res)
        body += L
        rf, po = res["rf"], res["po"]
        reg = rf[0].get("registration") or ""
        decision = "refined" if "refining" in reg else ("kept" if "kept" in reg else "-")
        summary.append(f"| {case} | {res['samples']:,} | {decision} | {med([x['wall'] for x in rf]):.2f} | "
                       f"{med([x['wall'] for x in po]):.2f} | {fmt_list([x['wall'] / y['wall'] for x, y in zip(rf, po)])} | **{r:.2f}** |")
        with open(os.path.join(a.work, f"{case}.json"), "w") as f:
            json.dump(res, f, indent=1)
    header += ["## Summary", "",
               f"Medians of {a.runs} runs, wall seconds of the whole processes.", "",
               "Registration: the default `--align auto` decision (\"refined\": the poses were refined before "
               "merging, which the wall time includes; each case's section gives the time without it).", "",
               "| case | samples | registration | rangefuse | Poisson depth 8 | rangefuse / Poisson per pair | median ratio |",
               "|---|---:|---|---:|---:|---|---:|"] + summary + [""]
    footer = [f"Load average after: {loadavg()}.", ""]
    text = "\n".join(header + ["## Cases", ""] + body + footer)
    print(text)
    if a.save:
        p = os.path.join(REPO, "bench", "results", f"speed-{now:%Y-%m-%d}.md")
        with open(p, "w") as f:
            f.write(text)
        log(f"wrote {p}")


main()
PY
