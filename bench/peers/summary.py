"""Condensed table of a bench/peers results JSON: one row per method, one column per
case, each cell "Chamfer / time s" (Chamfer in the case's unit), the best Chamfer of
each case in bold. Used for the README.

  python bench/peers/summary.py out/peers/results.json
"""

from __future__ import annotations

import json
import sys


def unit(voxel):
    e = 0
    while voxel * 10 ** e < 1.0 and e < 12:
        e += 3
    return 10 ** e, {0: "", 3: "1e-3", 6: "um"}.get(e, f"1e-{e}")


def main(path):
    with open(path) as f:
        data = json.load(f)
    cases = data["cases"]
    methods = []
    for c in cases:
        for r in c["rows"]:
            if r["method"] not in methods:
                methods.append(r["method"])
    head = "| method | " + " | ".join(f"({c['case']}) {unit(c['voxel'])[1]}" for c in cases) + " |"
    lines = [head, "|---|" + "---:|" * len(cases)]
    best = {}
    for c in cases:
        ok = [r["compare"]["chamfer"] for r in c["rows"] if r["status"] == "ok"]
        best[c["case"]] = min(ok) if ok else None
    for m in methods:
        cells = []
        for c in cases:
            r = next((r for r in c["rows"] if r["method"] == m), None)
            if r is None:
                cells.append("")
            elif r["status"] != "ok":
                st = r["status"]
                st = "timeout" if st.startswith("timeout") else "skipped" if st.startswith("skipped") else "failed"
                cells.append(f"{st} / {r.get('time_s', 0):.0f}" if st != "skipped" else st)
            else:
                sc = unit(c["voxel"])[0]
                ch = r["compare"]["chamfer"]
                txt = f"{ch * sc:.3g}"
                if ch == best[c["case"]]:
                    txt = f"**{txt}**"
                cells.append(f"{txt} / {r['time_s']:.0f}")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1])
