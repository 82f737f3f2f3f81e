"""rangefuse.distributed: the tiled reconstruction as Dask tasks on a LocalCluster of two
worker processes gives the command line's mesh, byte for byte, and reuses finished
tiles on a rerun, with the ``rangefuse`` command that ``pip install`` put beside the
interpreter. Skipped when dask.distributed is missing."""

from __future__ import annotations

import os
import sysconfig
import subprocess
from pathlib import Path

import pytest

dd = pytest.importorskip("dask.distributed")

from rangefuse.distributed import find_executable, reconstruct  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SCANS = [REPO / "data" / "bunny" / "bun000.ply", REPO / "data" / "bunny" / "bun045.ply"]


def _exe() -> str:
    """The rangefuse command the package installed (no other is needed)."""
    os.environ.pop("RANGEFUSE_EXE", None)
    exe = find_executable()
    assert Path(exe).parent == Path(sysconfig.get_path("scripts")), exe
    return exe


def test_dask_run_gives_the_command_line_mesh_and_reuses_tiles(tmp_path: Path) -> None:
    exe = _exe()
    for s in SCANS:
        if not s.is_file():
            pytest.skip(f"{s} not found")
    cli = tmp_path / "cli.ply"
    subprocess.run(
        [exe, "reconstruct", *map(str, SCANS), "-o", str(cli), "--voxel", "0.001",
         "--memory-limit", "64MB", "--tile-bricks", "4", "-q", "--threads", "2"],
        check=True,
    )
    out = tmp_path / "dask.ply"
    work = tmp_path / "work"
    with dd.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, dd.Client(cluster) as client:
        info = reconstruct(SCANS, out, client, work_dir=work, memory_limit="64MB",
                           tile_bricks=4, voxel=0.001, executable=exe)
        assert info["tiles"] >= 8
        assert info["reused"] == 0
        assert out.read_bytes() == cli.read_bytes()
        # Two tiles lost (a worker died): the rerun redoes only those.
        (work / "meshes" / "000001.mesh").unlink()
        (work / "meshes" / "000003.mesh").unlink()
        out.unlink()
        again = reconstruct(SCANS, out, client, work_dir=work, memory_limit="64MB",
                            tile_bricks=4, voxel=0.001, executable=exe)
        assert again["reused"] == info["tiles"] - 2
        assert out.read_bytes() == cli.read_bytes()
        with pytest.raises(RuntimeError, match="unknown size unit"):
            reconstruct(SCANS, tmp_path / "x.ply", client, work_dir=tmp_path / "w2",
                        memory_limit="2XB", executable=exe)


def test_missing_executable_is_one_clear_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist"):
        find_executable(tmp_path / "no-such-rangefuse")
