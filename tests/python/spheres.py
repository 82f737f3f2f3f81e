"""Latitude-longitude spheres for the Python tests (shared by the test modules)."""

from __future__ import annotations

import numpy as np


def uv_sphere(
    rings: int = 48, segments: int = 96, radius: float = 1.0, bump: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """A closed latitude-longitude sphere: float64 (n, 3) vertices, int64 (m, 3) faces,
    counter-clockwise seen from outside. ``bump`` > 0 makes the radius
    ``radius * (1 + bump sin 5t cos 7p)`` (no symmetry for a registration to slide
    along); the poles stay at ``radius``."""
    th = np.pi * np.arange(1, rings) / rings
    ph = 2 * np.pi * np.arange(segments) / segments
    t, p = np.meshgrid(th, ph, indexing="ij")
    r = 1 + bump * np.sin(5 * t) * np.cos(7 * p)
    ring = (r[..., None] * np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)).reshape(-1, 3)
    v = np.vstack([[0.0, 0.0, 1.0], ring, [0.0, 0.0, -1.0]]) * radius
    south = len(v) - 1

    def idx(i: int, j: int) -> int:
        return 1 + (i - 1) * segments + j % segments

    f = []
    for j in range(segments):
        f.append([0, idx(1, j), idx(1, j + 1)])
        f.append([south, idx(rings - 1, j + 1), idx(rings - 1, j)])
    for i in range(1, rings - 1):
        for j in range(segments):
            f.append([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)])
            f.append([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)])
    return v, np.array(f, dtype=np.int64)
