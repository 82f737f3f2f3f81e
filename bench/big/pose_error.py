#!/usr/bin/env python3
"""Pose errors of registered range maps against the true poses, gauge-free.

    python bench/big/pose_error.py TRUE.conf POSES.conf [POSES.conf ...]

Each .conf is Stanford's format (`bmesh <file> tx ty tz qx qy qz qw`, scan-to-world);
range maps are matched by file name. Every range map stands for five points of its
own frame: its view's centre and four points around it at the viewing distance
(`--distance`, default 3: the facade campaign of bench/big.sh; scan frame: the scanner
at the origin looking down -z). The points of all range maps under POSES are moved by
the one rigid motion that best puts them on their true positions (least squares,
Kabsch), which removes the gauge a registration is free to choose (the range map it
held fixed); what is left is each range map's own error. Printed per POSES file: the
gauge motion, the mean point error before and after it, the median and largest per
range map, and the RMS error along each world axis (for the facade: x along the
street, y up, z out of the wall).
"""

import sys

import numpy as np


def read(path):
    poses = {}
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t or t[0] != "bmesh":
                continue
            name = t[1].replace("\\", "/").split("/")[-1]
            tx, ty, tz, x, y, z, w = map(float, t[2:9])
            r = np.array(
                [
                    [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                    [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                    [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                ]
            )
            poses[name] = (r, np.array([tx, ty, tz]))
    return poses


def main(argv):
    args = [a for a in argv if not a.startswith("--distance=")]
    d = next((float(a.split("=", 1)[1]) for a in argv if a.startswith("--distance=")), 3.0)
    if len(args) < 2:
        sys.exit(__doc__)
    local = np.array([[0, 0, -d], [1, 0.75, -d], [-1, 0.75, -d], [1, -0.75, -d], [-1, -0.75, -d]])
    truth = read(args[0])
    names = sorted(truth)
    at = lambda poses: np.vstack([(poses[n][0] @ local.T).T + poses[n][1] for n in names])
    b = at(truth)
    for path in args[1:]:
        poses = read(path)
        missing = [n for n in names if n not in poses]
        if missing:
            sys.exit(f"{path}: no pose for {missing[0]} (and {len(missing) - 1} more)")
        a = at(poses)
        ca, cb = a.mean(0), b.mean(0)
        u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
        s = np.diag([1, 1, np.sign(np.linalg.det(vt.T @ u.T))])
        r = vt.T @ s @ u.T
        fixed = (r @ (a - ca).T).T + cb
        per = np.linalg.norm(fixed - b, axis=1).reshape(len(names), len(local)).mean(1)
        raw = np.linalg.norm(a - b, axis=1).mean()
        rms = np.sqrt(((fixed - b) ** 2).mean(0))
        print(
            f"{path}: gauge motion {np.linalg.norm(cb - ca):.3g}, mean error {raw:.3g} before it, "
            f"{per.mean():.3g} after (median {np.median(per):.3g}, largest {per.max():.3g} "
            f"{names[per.argmax()]}); RMS x {rms[0]:.3g} y {rms[1]:.3g} z {rms[2]:.3g}"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
