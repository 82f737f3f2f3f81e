"""The bundled Stanford bunny range scans (10 scans, 362,272 samples)."""

from __future__ import annotations

import numpy as np
import pytest

import rangefuse


@pytest.fixture(scope="module")
def bunny(bunny_conf):
    return rangefuse.load(bunny_conf)


def test_counts(bunny):
    assert len(bunny) == 10
    assert bunny.num_samples == 362272
    assert sum(len(rm) for rm in bunny) == 362272
    assert bunny.origin == (0.0, 0.0, 0.0)


def test_range_maps(bunny):
    for rm in bunny:
        n = len(rm)
        assert rm.points.dtype == np.float32 and rm.points.shape == (n, 3)
        assert rm.grid_shape == (400, 512)
        g = rm.grid
        assert g.shape == (400, 512)
        assert (g >= 0).sum() == n
        assert set(np.unique(g[g >= 0])) == set(range(n))
        assert rm.path is not None and rm.path.endswith(rm.name + ".ply")
        assert rm.dropped_nonfinite == 0


def test_transforms_are_rigid(bunny):
    for rm in bunny:
        t = rm.transform
        assert t.dtype == np.float64 and t.shape == (4, 4)
        np.testing.assert_array_equal(t[3], [0, 0, 0, 1])
        r = t[:3, :3]
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-9)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-9)


def test_normals(bunny):
    for rm in bunny:
        assert rm.normal_source == "grid"
        n = rm.normals
        assert n.dtype == np.float32 and n.shape == (len(rm), 3)
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)


def test_bounds(bunny):
    b = bunny.bounds
    assert b.shape == (2, 3)
    ext = b[1] - b[0]
    # The bunny is about 15 x 16 x 12 cm.
    assert np.all(ext > 0.1) and np.all(ext < 0.25)
    allpts = np.concatenate([rm.world_points() for rm in bunny])
    np.testing.assert_allclose(allpts.min(axis=0), b[0], atol=1e-7)
    np.testing.assert_allclose(allpts.max(axis=0), b[1], atol=1e-7)


def test_gil_is_released_while_loading(bunny_conf):
    # A Python thread keeps running while load reads and estimates: it records the
    # times at which it ran, and some fall well inside the calls. The bunny loads in a
    # fraction of a second, so it is loaded again until the calls have lasted 0.6 s in
    # all: long enough to tell, on any machine.
    import threading
    import time

    ticks: list[float] = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    calls: list[tuple[float, float]] = []
    try:
        while sum(e - s for s, e in calls) < 0.6:
            start = time.perf_counter()
            rangefuse.load(bunny_conf)
            calls.append((start, time.perf_counter()))
    finally:
        stop.set()
        t.join()
    # Ticks within a call, away from its ends (where the thread may run between calls).
    inside = [x for x in ticks if any(s + 0.05 * (e - s) < x < e - 0.05 * (e - s) for s, e in calls)]
    total = sum(e - s for s, e in calls)
    assert len(inside) > 10, f"{len(inside)} ticks during {len(calls)} loads of {total:.3f} s in all"
