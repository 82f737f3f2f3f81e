"""The tiled path from Python: ``plan_tiles``, ``run_tile`` and ``merge_tiles`` in the
calling process, and ``rangefuse.distributed.reconstruct`` running them (the plan's
range-map passes and the tiles as separate tasks) on a LocalCluster of two worker
processes, give the bytes of ``rangefuse reconstruct --memory-limit``, run by the
command that ``pip install`` put beside the interpreter, the only ``rangefuse`` on
PATH, which are the bytes of its in-core run. Options pass through by their names; refused ones raise ``ParameterError``
before any task; a rerun reuses the plan and the finished tiles."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path
from typing import Any, Iterator, List

import pytest

import rangefuse
import rangefuse.distributed

dd = pytest.importorskip("dask.distributed")

BUNNY = Path(__file__).resolve().parents[2] / "data" / "bunny"
CONF = BUNNY / "bun.conf"
TWO = [BUNNY / "bun000.ply", BUNNY / "bun045.ply"]
# A coarse voxel (about four sample spacings) keeps the runs short; tiles of 4 bricks
# give the bunny several tiles and seams.
TILED = ["--voxel", "0.002", "--memory-limit", "64MB", "--tile-bricks", "4"]
TILED_KW: dict[str, Any] = {"voxel": 0.002, "memory_limit": "64MB", "tile_bricks": 4}


def _packaged_command() -> str:
    """PATH reduced to the scripts folder of this interpreter (where ``pip install``
    put the ``rangefuse`` command) and the folders that hold no other ``rangefuse``."""
    scripts = Path(sysconfig.get_path("scripts"))
    exe = scripts / ("rangefuse.exe" if os.name == "nt" else "rangefuse")
    assert exe.is_file(), exe
    others = [d for d in os.environ.get("PATH", "").split(os.pathsep)
              if d and Path(d).resolve() != scripts.resolve() and not (Path(d) / exe.name).exists()]
    os.environ["PATH"] = os.pathsep.join([str(scripts), *others])
    assert shutil.which("rangefuse") == str(exe)
    return str(exe)


@pytest.fixture(scope="module")
def command() -> Iterator[str]:
    saved = os.environ.get("PATH", "")
    try:
        yield _packaged_command()
    finally:
        os.environ["PATH"] = saved


@pytest.fixture(scope="module")
def client(command: str) -> Iterator[Any]:
    # The workers start with the reduced PATH; they run no command at all.
    with dd.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                         dashboard_address=None) as cluster, dd.Client(cluster) as c:
        yield c


def _cli(command: str, inputs: List[Path], out: Path, *flags: str) -> bytes:
    subprocess.run([command, "reconstruct", *map(str, inputs), "-o", str(out), *TILED,
                    *flags, "-q"], check=True)
    return out.read_bytes()


def _in_core(command: str, inputs: List[Path], out: Path, *flags: str) -> bytes:
    """The command's in-core run (no memory limit) at the voxel of ``TILED``: the bytes
    every tiled run writes (the triangles merged by cell into the in-core order)."""
    subprocess.run([command, "reconstruct", *map(str, inputs), "-o", str(out),
                    "--voxel", "0.002", *flags, "-q"], check=True)
    return out.read_bytes()


def test_dask_run_is_the_command_lines_mesh_and_a_rerun_reuses_tiles(
    tmp_path: Path, command: str, client: Any
) -> None:
    cli = _cli(command, [CONF], tmp_path / "cli.ply")
    out = tmp_path / "dask.ply"
    work = tmp_path / "work"
    with dd.get_task_stream(client) as ts:
        info = rangefuse.distributed.reconstruct(CONF, out, client, work_dir=work, **TILED_KW)
    assert out.read_bytes() == cli
    plan = info["plan"]
    assert info["tiles"] == plan["tiles"] >= 8 and plan["range_maps"] == 10
    assert info["reused"] == 0 and not info["plan_reused"] and info["replaced"] == []
    assert [r["index"] for r in info["tile_results"]] == plan["tile_ids"]
    assert sum(r["triangles"] for r in info["tile_results"]) >= info["triangles"] > 10_000
    assert info["merge"]["mismatched"] == 0 and info["merge"]["seam_vertices"] > 0
    # Each range map's pass and each tile was a task of its own, spread over both
    # workers.
    names = [t["key"].split("-")[0] for t in ts.data]
    assert names.count("_plan_range_map") == 10
    assert names.count("run_tile") == info["tiles"]
    assert names.count("_plan_start") == names.count("_plan_finish") == 1
    assert len({t["worker"] for t in ts.data}) == 2

    # Two tiles lost (a worker died): the rerun reuses the plan and the other tiles.
    (work / "meshes" / "000001.mesh").unlink()
    (work / "meshes" / "000003.mesh").unlink()
    out.unlink()
    again = rangefuse.distributed.reconstruct(CONF, out, client, work_dir=work, **TILED_KW)
    assert again["plan_reused"] and again["reused"] == info["tiles"] - 2
    assert [r["index"] for r in again["tile_results"] if not r["reused"]] == [1, 3]
    assert out.read_bytes() == cli


def test_the_registration_runs_in_the_plan_as_on_the_command_line(
    tmp_path: Path, command: str, client: Any
) -> None:
    # The bunny at Stanford's poses, refined (align="on"): the poses of the command
    # line's tiled run, so its bytes; the plan's dict reports the step.
    cli = _cli(command, [CONF], tmp_path / "cli.ply", "--align", "on")
    out = tmp_path / "dask.ply"
    info = rangefuse.distributed.reconstruct(
        CONF, out, client, work_dir=tmp_path / "w", align="on", **TILED_KW
    )
    assert out.read_bytes() == cli
    reg = info["registration"]
    assert reg["mode"] == "on" and reg["decision"] == "refined"
    assert len(reg["motions"]) == 9 and reg["dropped"] == []
    run = reg["run"]
    assert run["refined"]["rounds"] >= 1 and run["dropped"] == []
    assert 0 < run["most_held_samples"] <= run["total_samples"]
    # The default (auto) keeps Stanford's poses: the bytes of align="off".
    auto = rangefuse.plan_tiles(CONF, tmp_path / "auto", **TILED_KW)["registration"]
    assert auto["decision"] == "kept" and auto["run"]["check"]["needed"] is False


def test_adaptive_support_runs_in_the_plan_as_on_the_command_line(
    tmp_path: Path, command: str, client: Any
) -> None:
    # adaptive=True: the misalignment measure in the plan's finish task, the samples'
    # radii in the tile files; the command line's tiled bytes, which are the in-core
    # bytes, and the plan's dict reports the measure.
    cli = _cli(command, TWO, tmp_path / "cli.ply", "--adaptive")
    out = tmp_path / "dask.ply"
    info = rangefuse.distributed.reconstruct(
        TWO, out, client, work_dir=tmp_path / "w", adaptive=True, **TILED_KW
    )
    assert out.read_bytes() == cli
    assert cli == _in_core(command, TWO, tmp_path / "core.ply", "--adaptive")
    plan = rangefuse.plan_tiles(TWO, tmp_path / "w", adaptive=True, **TILED_KW)
    assert plan["reused"]
    m = plan["misalignment"]
    assert m["measured"] > 0 and m["blocks"] >= 1 and m["h_max"] > plan["h"]
    assert rangefuse.plan_tiles(TWO, tmp_path / "f", **TILED_KW)["misalignment"] is None


def test_options_pass_through_by_name_and_change_the_mesh(
    tmp_path: Path, command: str, client: Any
) -> None:
    flags = ["--operator", "imls", "--weights", "geodesic", "--extractor", "mc",
             "--no-confidence", "--support", "0.3"]
    cli = _cli(command, TWO, tmp_path / "cli.ply", *flags)
    out = tmp_path / "dask.ply"
    rangefuse.distributed.reconstruct(
        TWO, out, client, work_dir=tmp_path / "w1", operator="imls", weights="geodesic",
        extractor="mc", confidence=False, support=0.3, **TILED_KW,
    )
    assert out.read_bytes() == cli == _in_core(command, TWO, tmp_path / "core.ply", *flags)
    # The defaults, in this process with the steps themselves: the command's mesh of
    # the defaults, another than the options'.
    default = _cli(command, TWO, tmp_path / "cli-default.ply")
    assert default != cli
    work = tmp_path / "w2"
    plan = rangefuse.plan_tiles(TWO, work, **TILED_KW)
    assert plan["plan"] == str(work / "plan.txt") and not plan["reused"]
    for i in plan["tile_ids"]:
        assert not rangefuse.run_tile(plan["plan"], i, threads=1)["reused"]
    assert rangefuse.run_tile(work, 0)["reused"]
    # The merge streams in Rust: Python holds nothing of the mesh (a process of its
    # own, so that no other thread, such as the Dask client's, allocates meanwhile).
    merge = ("import sys, tracemalloc, json, rangefuse; tracemalloc.start(); "
             "r = rangefuse.merge_tiles(sys.argv[1], sys.argv[2]); "
             "print(json.dumps([r, tracemalloc.get_traced_memory()[1]]))")
    run = subprocess.run([sys.executable, "-c", merge, str(work), str(tmp_path / "steps.ply")],
                         check=True, capture_output=True, text=True)
    merged, peak = json.loads(run.stdout)
    assert (tmp_path / "steps.ply").read_bytes() == default
    # The mesh's positions alone, as float64 arrays, would be 24 bytes a vertex.
    assert peak < 65_536 < merged["vertices"] * 24
    assert rangefuse.plan_tiles(TWO, work, **TILED_KW)["reused"]


def test_emc_runs_in_the_tiles_as_on_the_command_line(tmp_path: Path, command: str) -> None:
    # Extended Marching Cubes (each tile over its own cells and a halo of cells, its
    # feature vertices welded by cell): the steps in this process give the bytes of the
    # command's tiled run, which is the in-core mesh (tests/tiles_emc.rs).
    flags = ["--extractor", "emc", "--operator", "rimls"]
    cli = _cli(command, TWO, tmp_path / "cli.ply", *flags)
    work = tmp_path / "w"
    plan = rangefuse.plan_tiles(TWO, work, extractor="emc", operator="rimls", **TILED_KW)
    for i in plan["tile_ids"]:
        rangefuse.run_tile(plan["plan"], i)
    merged = rangefuse.merge_tiles(work, tmp_path / "steps.ply")
    assert (tmp_path / "steps.ply").read_bytes() == cli
    assert cli == _in_core(command, TWO, tmp_path / "core.ply", *flags)
    assert merged["mismatched"] == 0 and merged["features"] > 0


@pytest.mark.parametrize("options, match", [
    ({"align": "off", "align_rounds": 2}, "align_rounds cannot be used with align"),
    ({"min_component": 0.01}, "its pieces cross tiles"),
    ({"target_faces": 1000}, "the simplification orders its collapses over the whole mesh"),
    ({"kappa": 3.0}, "kappa needs adaptive=True"),
    ({"voxel": "fine"}, "parameter voxel = 'fine': expected a number"),
    ({"memory_limit": "2XB"}, "memory_limit: unknown size unit 'xb'"),
    ({"tile_bricks": 0}, "tile_bricks = 0 is out of range"),
])
def test_refused_options_raise_parameter_error_before_any_task(
    tmp_path: Path, options: dict[str, Any], match: str
) -> None:
    # No client: the options are checked before anything is submitted.
    with pytest.raises(rangefuse.ParameterError, match=match):
        rangefuse.distributed.reconstruct(TWO, tmp_path / "m.ply", None, **options)
    with pytest.raises(rangefuse.ParameterError, match=match):
        rangefuse.plan_tiles(TWO, tmp_path / "work", **options)
    assert not (tmp_path / "work").exists()


def test_other_mistakes_are_the_librarys_exceptions(tmp_path: Path) -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'voxl'"):
        rangefuse.distributed.reconstruct(TWO, tmp_path / "m.ply", None, voxl=0.002)
    with pytest.raises(rangefuse.UnsupportedOutputError, match="m.xyz"):
        rangefuse.distributed.reconstruct(TWO, tmp_path / "m.xyz", None)
    with pytest.raises(rangefuse.ScanNotFoundError):
        rangefuse.plan_tiles([tmp_path / "none.ply"], tmp_path / "w")
    work = tmp_path / "work"
    plan = rangefuse.plan_tiles(TWO, work, **TILED_KW)
    with pytest.raises(rangefuse.ParameterError, match="does not exist: the plan has"):
        rangefuse.run_tile(work, plan["tiles"])
    with pytest.raises(rangefuse.RangefuseError, match="tile 0 is not done"):
        rangefuse.merge_tiles(work, tmp_path / "m.ply")
    (work / "plan.txt").write_text("rangefuse-plan 1\n")
    with pytest.raises(rangefuse.FormatError, match="plan.txt: line 1"):
        rangefuse.run_tile(work, 0)
