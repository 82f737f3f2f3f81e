"""Condensed tables of a bench/peers results JSON, one row per method, one column per
case: "Chamfer / accuracy median" (in the case's unit; the gauge-free figures for a
registered rangefuse row, marked with a dagger), the best of each in bold; then the same
with the wall times. Used for the README and the summary of bench/results/peers.md.

  python bench/peers/summary.py out/peers/results.json [--times] [--cases=a,b,c]
  python bench/peers/summary.py out/peers/results.json --topology   # (g) against (a)
"""

from __future__ import annotations

import json
import sys


def unit(c):
    e = 0
    while c.get("spacing", c["voxel"]) * 10 ** e < 1.0 and e < 12:
        e += 3
    return 10 ** e, {0: "", 3: "1e-3", 6: "um"}.get(e, f"1e-{e}")


def score(r):
    """As bench.py: gauge-free for a registered result, plain otherwise."""
    return r["compare_rigid"] if r.get("registered") and "compare_rigid" in r else r["compare"]


def label(c, r):
    """The row's method; in a (g) case the rangefuse row is "rangefuse" (the default at
    that resolution) and pymeshlab's Poisson is at the matched depth."""
    if c.get("resolution"):
        if r["group"] == "rangefuse":
            return "rangefuse"
        if r["group"] == "pymeshlab" and r["method"].startswith("poisson"):
            return "poisson (matched depth)"
    return r["method"]


def g3(x):
    return f"{x:.3g}"


def main(path, times=False, only=()):
    with open(path) as f:
        data = json.load(f)
    cases = [c for c in data["cases"] if not only or c["case"] in only]
    methods = []
    for c in cases:
        for r in c["rows"]:
            # The rangefuse row of a (g) case is the default at that resolution.
            m = label(c, r)
            if m not in methods:
                methods.append(m)
    head = "| method | " + " | ".join(f"({c['case']}) {unit(c)[1]}" for c in cases) + " |"
    lines = [head, "|---|" + "---:|" * len(cases)]
    best = {}
    for c in cases:
        ok = [score(r) for r in c["rows"] if r["status"] == "ok"]
        best[c["case"]] = (min((k["chamfer"] for k in ok), default=None),
                           min((k["accuracy"]["median"] for k in ok), default=None))
    for m in methods:
        cells = []
        for c in cases:
            r = next((r for r in c["rows"] if label(c, r) == m), None)
            if r is None:
                cells.append("")
            elif r["status"] != "ok":
                st = r["status"]
                st = "timeout" if st.startswith("timeout") else "skipped" if st.startswith("skipped") else "failed"
                cells.append(f"{st}" + (f" / {r.get('time_s', 0):.0f} s" if times and st != "skipped" else ""))
            else:
                sc = unit(c)[0]
                k = score(r)
                ch, am = k["chamfer"], k["accuracy"]["median"]
                a = g3(ch * sc)
                b = g3(am * sc)
                if ch == best[c["case"]][0]:
                    a = f"**{a}**"
                if am == best[c["case"]][1]:
                    b = f"**{b}**"
                mark = "&dagger;" if r.get("registered") else ""
                cells.append(f"{a} / {b}{mark}" + (f" / {r['time_s']:.0f} s" if times else ""))
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    print("\n".join(lines))


def topology(path):
    """Topology of the default rangefuse mesh at each resolution of (g), beside the
    default resolution's of (a) (issue 21: one component, boundary loops no more than
    the default resolution's, no non-manifold vertex or edge)."""
    with open(path) as f:
        data = json.load(f)
    lines = ["| case | voxel | Chamfer | acc. med | components | boundary loops | non-manifold vertices / edges | triangles |",
             "|---|---:|---:|---:|---:|---:|---|---:|"]
    for c in data["cases"]:
        if c["case"] != "a" and not c.get("resolution"):
            continue
        r = next((r for r in c["rows"] if r["group"] == "rangefuse"), None)
        if r is None or r["status"] != "ok":
            continue
        sc, u = unit(c)
        k, t = score(r), r["compare"]["topology"]
        lines.append(f"| ({c['case']}) {r['method']} | {c['voxel'] * 1e3:.3g} mm | {g3(k['chamfer'] * sc)} {u} | "
                     f"{g3(k['accuracy']['median'] * sc)} {u} | {t['components']} | {t['boundary_loops']} | "
                     f"{t['non_manifold_vertices']} / {t['non_manifold_edges']} | {t['faces']:,} |")
    print("\n".join(lines))


if __name__ == "__main__":
    if "--topology" in sys.argv[2:]:
        topology(sys.argv[1])
        sys.exit()
    args = sys.argv[2:]
    only = next((a.split("=", 1)[1].split(",") for a in args if a.startswith("--cases=")), ())
    main(sys.argv[1], "--times" in args, only)
