"""progress= on the long calls: a callable receives (stage, done, total); True draws tqdm bars."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rangefuse
from spheres import uv_sphere


class Recorder:
    def __init__(self) -> None:
        self.calls: list[tuple[str, int, int]] = []

    def __call__(self, stage: str, done: int, total: int) -> None:
        self.calls.append((stage, done, total))

    def stages(self) -> list[str]:
        out: list[str] = []
        for s, _, _ in self.calls:
            if not out or out[-1] != s:
                out.append(s)
        return out

    def check(self) -> None:
        """Every stage starts at 0, never goes back, and ends at its total."""
        assert self.calls, "no progress reported"
        runs: list[list[tuple[str, int, int]]] = []
        for c in self.calls:
            if c[1] == 0 and (not runs or runs[-1][-1][1] == runs[-1][-1][2]):
                runs.append([c])
            else:
                runs[-1].append(c)
        for run in runs:
            stage, _, total = run[0]
            assert all(s == stage and t == total for s, _, t in run), run
            done = [d for _, d, _ in run]
            assert done == sorted(done) and done[-1] == total, run


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("campaign")
    rangefuse.simulate(uv_sphere(24, 48), out, views=4, width=64, height=48, seed=2)
    return out


def test_simulate_reports_its_stages(tmp_path: Path) -> None:
    rec = Recorder()
    info = rangefuse.simulate(uv_sphere(24, 48), tmp_path / "s", views=3, width=48, height=32, seed=1, progress=rec)
    assert len(info["views"]) == 3
    rec.check()
    assert len(rec.stages()) >= 1


def test_weights_and_reconstruct_report_every_stage(campaign: Path) -> None:
    scans = rangefuse.load(campaign / "scans.conf")
    rec = Recorder()
    w = rangefuse.compute_weights(scans, progress=rec)
    assert len(w) == 4
    rec.check()
    assert rec.stages()[:2] == ["graphs", "weights"], rec.stages()
    rec = Recorder()
    mesh = rangefuse.reconstruct(scans, progress=rec, threads=2)
    rec.check()
    assert "graphs" in rec.stages() and len(rec.stages()) >= 3, rec.stages()
    # Progress does not change the result.
    plain = rangefuse.reconstruct(scans, threads=1)
    np.testing.assert_array_equal(mesh.vertices, plain.vertices)
    np.testing.assert_array_equal(mesh.faces, plain.faces)


def test_progress_true_draws_tqdm_bars(campaign: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("tqdm")
    scans = rangefuse.load(campaign / "scans.conf")
    mesh = rangefuse.reconstruct(scans, progress=True)
    assert len(mesh) > 0
    err = capsys.readouterr().err
    assert "graphs" in err or "weights" in err, err
    for off in (False, None):
        assert len(rangefuse.reconstruct(scans, progress=off)) == len(mesh)


def test_a_failing_callback_raises_and_bad_values_are_refused(campaign: Path) -> None:
    scans = rangefuse.load(campaign / "scans.conf")

    def boom(stage: str, done: int, total: int) -> None:
        raise KeyError(stage)

    with pytest.raises(KeyError):
        rangefuse.compute_weights(scans, progress=boom)
    with pytest.raises(rangefuse.ParameterError, match="progress"):
        rangefuse.reconstruct(scans, progress="yes")  # type: ignore[arg-type]
