"""Tiled reconstruction on a Dask cluster: the three steps of the command line
(``rangefuse plan``, one ``rangefuse tile`` per tile, ``rangefuse merge``) run as Dask
tasks, so that the tiles are spread over the workers::

    from dask.distributed import Client
    import rangefuse.distributed

    client = Client("scheduler:8786")
    info = rangefuse.distributed.reconstruct(
        ["/shared/scans/statue.aln"], "/shared/out/statue.ply", client=client,
        work_dir="/shared/work/statue", memory_limit="2GB",
    )
    print(info["tiles"], "tiles,", info["reused"], "reused")

Requirements:

- The work folder (and the inputs and the output) must be on **shared storage** that
  every worker sees at the same path (NFS, a parallel file system, or one machine's
  disk for a ``LocalCluster``): the plan task writes the tile files there, the tile
  tasks read them and write their meshes there, the merge task reads them all.
- The ``rangefuse`` command must be installed on every worker (``executable=`` names
  it when it is not on ``PATH``).

The steps are the command line's, so a run gives the same mesh, byte for byte, as
``rangefuse reconstruct --memory-limit`` with the same arguments; and like it a run is
restartable: tiles finished by an earlier run in the same work folder are reused.
"""

from __future__ import annotations

import os
import re
import shutil
import sysconfig
import subprocess
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Union

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["reconstruct", "find_executable"]


def find_executable(executable: Optional[PathLike] = None) -> str:
    """The ``rangefuse`` command: ``executable`` when given, else ``$RANGEFUSE_EXE``,
    else the one this package installed (beside the Python interpreter's scripts), else
    ``rangefuse`` on ``PATH``. Raises ``FileNotFoundError`` when there is none."""
    for c in (executable, os.environ.get("RANGEFUSE_EXE")):
        if c:
            if not Path(c).is_file():
                raise FileNotFoundError(f"rangefuse executable {c} does not exist")
            return str(c)
    packaged = Path(sysconfig.get_path("scripts")) / ("rangefuse.exe" if os.name == "nt" else "rangefuse")
    if packaged.is_file():
        return str(packaged)
    found = shutil.which("rangefuse")
    if found is None:
        raise FileNotFoundError(
            "the rangefuse command is not on PATH; install it (cargo install --path "
            "crates/rangefuse-cli) or pass executable="
        )
    return found


def _run(args: List[str]) -> str:
    """Runs a rangefuse command; its one-line error becomes a ``RuntimeError``."""
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        lines = [line for line in p.stderr.strip().splitlines() if line]
        errors = [line for line in lines if line.startswith("error:")]
        message = (errors or lines or [f"{args[0]} exited with {p.returncode}"])[0]
        raise RuntimeError(message)
    return p.stdout


def _plan_task(args: List[str]) -> int:
    out = _run(args)
    m = re.search(r"^plan: ([\d,]+) tiles", out, re.M)
    if m is None:
        raise RuntimeError(f"unexpected output of rangefuse plan: {out!r}")
    return int(m.group(1).replace(",", ""))


def _tile_task(exe: str, plan: str, index: int) -> bool:
    """Runs one tile; True when it was reused (done by an earlier run)."""
    out = _run([exe, "tile", plan, str(index), "-q", "--threads", "1"])
    return "reused" in out


def _merge_task(exe: str, plan: str, output: str, done: List[bool]) -> str:
    # `done` (the tiles' results) only orders this task after every tile.
    del done
    return _run([exe, "merge", plan, "-o", output, "-q"])


#: The mesh output extensions ``rangefuse merge`` writes (io/mesh_format.rs).
_MESH_OUTPUTS = (".ply", ".obj", ".stl", ".off", ".glb")


def reconstruct(
    inputs: Union[PathLike, Sequence[PathLike]],
    output: PathLike,
    client: Any,
    *,
    work_dir: Optional[PathLike] = None,
    memory_limit: str = "2GB",
    tile_bricks: Optional[int] = None,
    voxel: Optional[float] = None,
    smoothing: Optional[float] = None,
    operator: Optional[str] = None,
    weights: Optional[str] = None,
    executable: Optional[PathLike] = None,
) -> Dict[str, Any]:
    """Reconstructs one mesh from ``inputs`` (PLY, ``.conf`` or ``.aln`` paths) into
    ``output`` (its format by extension, as ``rangefuse merge -o``: ``.ply``, ``.obj``,
    ``.stl``, ``.off``, ``.glb``) with the tiles run as tasks on the Dask ``client``.

    ``work_dir`` defaults to ``<output>.work`` beside the output (it must be shared
    storage, see the module docs). ``memory_limit`` is the budget of one tile (``"2GB"``,
    ``"512MB"``), which must also hold each range map whole; ``tile_bricks`` fixes the
    tile edge (in bricks of 8 cells) instead of the largest that fits; ``voxel`` (world
    units), ``smoothing`` (multiples of the spacing), ``operator`` (``"surfel"``,
    ``"imls"``) and ``weights`` (``"all"``, ``"geodesic"``, ``"sampling"``, ``"none"``)
    are the command line's flags.

    Returns ``{"tiles": count, "reused": tiles reused from an earlier run, "output":
    path, "work_dir": path, "report": the merge's one-line report}``. Raises
    ``RuntimeError`` with the command's one-line message when a step fails, and
    :class:`rangefuse.UnsupportedOutputError` for another output extension, before any
    task is submitted.
    """
    if os.path.splitext(os.fspath(output))[1].lower() not in _MESH_OUTPUTS:
        from rangefuse import UnsupportedOutputError

        raise UnsupportedOutputError(
            f"{os.fspath(output)}: unsupported mesh output (expected .ply, .obj, .stl, .off or .glb)"
        )
    exe = find_executable(executable)
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    ins = [os.fspath(p) for p in inputs]
    out = os.fspath(output)
    work = os.fspath(work_dir) if work_dir is not None else out + ".work"
    args = [exe, "plan", "-q", "-w", work, "--memory-limit", memory_limit]
    for flag, value in (
        ("--tile-bricks", tile_bricks),
        ("--voxel", voxel),
        ("--smoothing", smoothing),
        ("--operator", operator),
        ("--weights", weights),
    ):
        if value is not None:
            args += [flag, str(value)]
    args += ins
    count = client.submit(_plan_task, args, pure=False).result()
    plan = os.path.join(work, "plan.txt")
    tiles = [client.submit(_tile_task, exe, plan, i, pure=False) for i in range(count)]
    report = client.submit(_merge_task, exe, plan, out, tiles, pure=False).result()
    reused = sum(1 for r in client.gather(tiles) if r)
    return {
        "tiles": count,
        "reused": reused,
        "output": out,
        "work_dir": work,
        "report": report.strip(),
    }
