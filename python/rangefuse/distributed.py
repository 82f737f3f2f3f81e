"""Tiled reconstruction on a Dask cluster: the steps of the tiled path run as Dask
tasks, inside the workers (the library's own functions, no command, no parsing of
printed text), so that the range maps' passes and the tiles are spread over the
workers::

    from dask.distributed import Client
    import rangefuse.distributed

    client = Client("scheduler:8786")
    info = rangefuse.distributed.reconstruct(
        ["/shared/scans/statue.aln"], "/shared/out/statue.ply", client=client,
        work_dir="/shared/work/statue", memory_limit="2GB", voxel=0.0005,
    )
    print(info["tiles"], "tiles,", info["reused"], "reused")

The tasks, each a call of the compiled module with the GIL released:

1. the plan's start (the reuse check, every scan's bounds, the frame origin);
2. one task per range map: its read, normals and weights, spooled to the work folder;
3. the plan's finish: the registration step (with ``align`` ``"auto"``, the
   default, or ``"on"``: the check and the refinement of the poses, run in this one
   task on the spooled range maps, a few pairs at a time within ``memory_limit``,
   giving the poses of :func:`rangefuse.reconstruct`), the sample filter, the tiles,
   the binning into tile files and ``plan.txt`` (which records the decision and the
   refined motions);
4. one :func:`rangefuse.run_tile` per tile, the largest first;
5. :func:`rangefuse.merge_tiles`, which streams the welded mesh to the output (the
   mesh is never held in memory, by Rust or by Python; formats other than binary PLY
   hold it once, at the end).

Requirements: the work folder (and the inputs and the output) must be on **shared
storage** that every worker sees at the same path (NFS, a parallel file system, or
one machine's disk for a ``LocalCluster``); every worker has this package installed
(the same version). Nothing else: the ``rangefuse`` command is not used.

The steps are those of ``rangefuse reconstruct --memory-limit``, so a run gives the
same mesh, byte for byte, with the same options; and like it a run is restartable:
the plan and the tiles finished by an earlier run in the same work folder are
reused (reported in the result).
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Dict, List, Optional, Sequence, Union

from rangefuse import _rangefuse

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["reconstruct"]


def _merge_task(
    plan: str, output: str, ascii: bool, threads: Optional[int], tiles: List[Dict[str, Any]]
) -> Dict[str, Any]:
    """The merge, once every tile is done: ``tiles`` (the tiles' results) only orders
    this task after them."""
    del tiles
    return dict(_rangefuse.merge_tiles(plan, output, ascii=ascii, threads=threads))


def reconstruct(
    inputs: Union[PathLike, Sequence[PathLike]],
    output: PathLike,
    client: Any,
    *,
    work_dir: Optional[PathLike] = None,
    memory_limit: Union[str, int] = "2GB",
    tile_bricks: Optional[int] = None,
    threads: Optional[int] = None,
    ascii: bool = False,
    **options: Any,
) -> Dict[str, Any]:
    """Reconstructs one mesh from ``inputs`` (scan and alignment files, as
    :func:`rangefuse.load` takes them) into ``output`` (its format by extension:
    ``.ply``, binary unless ``ascii=True``; ``.obj``, ``.stl``, ``.off``, ``.glb``) with
    the plan's range-map passes and the tiles run as tasks on the Dask ``client``.

    ``work_dir`` defaults to ``<output>.work`` beside the output (it must be shared
    storage, see the module docs). ``memory_limit`` is the budget of one tile
    (``"2GB"``, ``"512MiB"``, or bytes), which must also hold each range map whole;
    ``tile_bricks`` fixes the tile edge (in bricks of 8 cells) instead of the largest
    that fits; ``threads`` the worker threads of each task (None: the worker process's
    shared pool, one thread per core).

    ``**options`` are the reconstruction's options under the names
    :func:`rangefuse.reconstruct` takes them (``voxel``, ``resolution``,
    ``smoothing``, ``operator``, ``weights``, ``support``, ``min_quality``, the
    weights' ``border``, ``k``, ``density``, ...; ``None`` leaves one at its default),
    given to the library's options builder as the command line gives its flags;
    ``align`` (``"auto"``, ``"on"``, ``"off"``) and the registration's options run the
    registration step in the plan's finish task (module docs), and ``adaptive=True``
    the misalignment measure there too (block by block within ``memory_limit``, the
    in-core values). Those the tiled path does not run (the clean-up's
    ``min_component`` and ``target_faces``) raise :class:`rangefuse.ParameterError`
    naming them, as does any option error; a bad output raises
    :class:`rangefuse.UnsupportedOutputError`. Both before any task is submitted.

    Returns a dict: ``output``, ``work_dir``, ``tiles`` (count), ``reused`` (tiles
    reused from an earlier run), ``plan_reused`` (the plan too), ``replaced`` (the
    reasons of tile files found damaged and made anew), ``vertices`` and
    ``triangles`` of the mesh, ``registration`` (the plan's registration step: its
    decision, the refined motions, the pairs dropped from the pose graph; the check's
    and the refinement's reports when the plan ran now), ``plan`` (what
    :func:`rangefuse.plan_tiles` returns),
    ``tile_results`` (what :func:`rangefuse.run_tile` returned for each tile, in
    order) and ``merge`` (what :func:`rangefuse.merge_tiles` returned). A failed task
    raises the library's exception (a :class:`rangefuse.RangefuseError`, or
    ``OSError``). The plan's warnings are emitted here as
    :class:`rangefuse.RangefuseWarning`.
    """
    out = os.fspath(output)
    settings = _rangefuse._tiled_options(
        output=out, ascii=ascii, memory_limit=memory_limit, tile_bricks=tile_bricks,
        **options,
    )
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    ins = [os.fspath(p) for p in inputs]
    work = os.fspath(work_dir) if work_dir is not None else out + ".work"

    start = client.submit(
        _rangefuse._plan_start, ins, work, settings, threads=threads, pure=False
    ).result()
    plan = start["reused"]
    if plan is None:
        maps = [
            client.submit(_rangefuse._plan_range_map, start, i, threads=threads, pure=False)
            for i in range(start["range_maps"])
        ]
        plan = client.submit(
            _rangefuse._plan_finish, start, maps, threads=threads, pure=False
        ).result()
        del maps
    for w in plan["warnings"]:
        warnings.warn(w, _rangefuse.RangefuseWarning, stacklevel=2)

    # The largest tiles first, so that no large one is left for the end.
    tiles = [
        client.submit(
            _rangefuse.run_tile, plan["plan"], i, threads=threads, pure=False,
            priority=int(plan["tile_samples"][i]),
        )
        for i in plan["tile_ids"]
    ]
    merged = client.submit(
        _merge_task, plan["plan"], out, ascii, threads, tiles, pure=False
    ).result()
    results = client.gather(tiles)
    return {
        "output": out,
        "work_dir": work,
        "tiles": plan["tiles"],
        "reused": sum(1 for r in results if r["reused"]),
        "plan_reused": plan["reused"],
        "replaced": [r["replaced"] for r in results if r["replaced"] is not None],
        "vertices": merged["vertices"],
        "triangles": merged["triangles"],
        "registration": plan["registration"],
        "plan": plan,
        "tile_results": results,
        "merge": merged,
    }
