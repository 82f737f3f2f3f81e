"""Error maps of the side-by-side benchmark: for each case, the most accurate rangefuse
mesh and the most accurate peer's mesh (by Chamfer distance), each coloured by the
distance of its vertices to the ground truth, on the same colour range.

Reads the results of a run of bench.py (its work folder: results.json and the meshes in
<case>/out/) and writes PNG pictures with `rangefuse compare --distances` and `rangefuse
render`. run.sh calls it after the benchmark; it can also run alone on an earlier run:

  python3 bench/peers/pictures.py [--work out/peers] [--out bench/results/peers-images]

Needs only the rangefuse CLI (target/release/rangefuse) and the Python standard library.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

# The view of each case: the bunny from the front, the planes face on (the step
# between the two sheets shows in the colours), the cube from a corner.
VIEWS = {"a": "front", "b": "front", "c": "front", "d": "front", "e": "35,30", "f": "front"}


def rf_bin():
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
    return os.path.join(target, "release", "rangefuse")


def best(rows, rangefuse):
    """The row with the lowest Chamfer distance among rangefuse's rows or the peers'."""
    ok = [r for r in rows if r.get("status") == "ok" and (r["group"] == "rangefuse") == rangefuse]
    return min(ok, key=lambda r: r["compare"]["chamfer"], default=None)


def mesh_of(case_dir, row, rows):
    """The output mesh of a row: rangefuse<i>.ply in the order of the rangefuse rows, the
    method's name otherwise (as bench.py names them)."""
    if row["group"] == "rangefuse":
        i = [r["method"] for r in rows if r["group"] == "rangefuse"].index(row["method"])
        return os.path.join(case_dir, "out", f"rangefuse{i}.ply")
    return os.path.join(case_dir, "out", f"{row['method']}.ply")


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"pictures: {' '.join(cmd[:2])} failed: {p.stderr.strip()[-300:]}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", default=os.path.join(REPO, "out", "peers"))
    ap.add_argument("--out", default=os.path.join(REPO, "bench", "results", "peers-images"))
    ap.add_argument("--size", default="480x480")
    a = ap.parse_args()
    results = os.path.join(a.work, "results.json")
    if not os.path.exists(results):
        raise SystemExit(f"pictures: {results} not found (run bench/peers/run.sh first)")
    with open(results) as f:
        data = json.load(f)
    os.makedirs(a.out, exist_ok=True)
    made = []
    for c in data["cases"]:
        case, rows = c["case"], c["rows"]
        pair = [best(rows, True), best(rows, False)]
        if None in pair:
            print(f"pictures: case ({case}): no successful rangefuse or peer row, skipped", file=sys.stderr)
            continue
        # One colour range for both: the larger of the two 95th percentiles of accuracy,
        # so that the better mesh shows darker and gross errors saturate.
        top = max(r["compare"]["accuracy"]["p95"] for r in pair)
        for r in pair:
            src = mesh_of(c["dir"], r, rows)
            if not os.path.exists(src):
                print(f"pictures: {src} missing, skipped", file=sys.stderr)
                continue
            who = "rangefuse" if r["group"] == "rangefuse" else r["method"]
            dist = os.path.join(c["dir"], "out", f"{who}-distances.ply")
            png = os.path.join(a.out, f"{case}-{who}.png")
            run([rf_bin(), "compare", src, c["truth"], "--samples", "1000", "--distances", dist, "-q", "--json"])
            run([rf_bin(), "render", dist, "-o", png, "--attribute", "distance", "--range", f"0,{top:.6g}",
                 "--view", VIEWS.get(case, "front"), "--size", a.size, "-q"])
            made.append({"case": case, "method": r["method"], "picture": os.path.relpath(png, REPO),
                         "chamfer": r["compare"]["chamfer"], "range_max": top})
            print(f"pictures: {os.path.relpath(png, REPO)} ({r['method']}, colour range 0 to {top:.3g})",
                  file=sys.stderr)
    with open(os.path.join(a.out, "pictures.json"), "w") as f:
        json.dump(made, f, indent=1)


if __name__ == "__main__":
    main()
