"""rangefuse: one triangle mesh from the aligned range maps of a 3D scanning campaign.

Start with :func:`load`, which reads PLY files and Stanford ``.conf`` / MeshLab ``.aln``
alignment files into a :class:`ScanSet` of :class:`RangeMap` objects whose data are plain
numpy arrays (usable with trimesh, Open3D or pymeshlab as they are)::

    import rangefuse
    scans = rangefuse.load("data/bunny/bun.conf")
    for rm in scans:
        print(rm.name, rm.points.shape, rm.normal_source)

Coordinates are stored as float32 relative to ``ScanSet.origin`` (``RangeMap.points``);
``RangeMap.world_points()`` gives float64 world coordinates.

:func:`simulate` turns a mesh into a scanning campaign whose truth is known (a virtual
range scanner), and :func:`compare` scores a mesh against a reference::

    info = rangefuse.simulate("bunny.ply", "campaign", views=10, seed=1)
    mesh = rangefuse.reconstruct(rangefuse.load("campaign/scans.conf"))
    report = rangefuse.compare(mesh, "campaign/truth.ply")
    print(report["chamfer"], report["fscore"]["fscore"])

:func:`render` draws what ``rangefuse render`` draws (a file, a ``Mesh``, a ``ScanSet``)
as a numpy image, and ``reconstruct(..., report="r.html")`` writes the HTML report of
``rangefuse reconstruct --report``; every function takes the command's options under
the same names (``--no-x`` is ``x=False``)::

    img = rangefuse.render(mesh, attribute="quality", views=4, output="mesh.png")
    mesh = rangefuse.reconstruct(scans, output="m.ply", report="m.html")

Every error is a :class:`RangefuseError`; each kind also derives from the builtin
exception it resembles (``FormatError`` is a ``ValueError``, ``MissingScanError`` a
``FileNotFoundError``, ``ScanReadError`` an ``OSError``, ...). Problems that do not stop
a load are emitted as :class:`RangefuseWarning` and kept in ``ScanSet.warnings``.

The long calls (:func:`reconstruct`, :func:`compute_weights`, :func:`simulate`) take
``progress=True`` (a tqdm bar per stage, a widget in notebooks) or a callable receiving
``(stage, done, total)``::

    mesh = rangefuse.reconstruct(scans, progress=True)
    mesh = rangefuse.reconstruct(scans, progress=lambda s, d, t: print(s, d, t))

Scans larger than memory take the tiled path in three steps, the command line's
``rangefuse plan``, ``tile`` and ``merge``: :func:`plan_tiles`, :func:`run_tile` for each
tile (in any process that sees the work folder) and :func:`merge_tiles`, each returning
a dict; :mod:`rangefuse.distributed` runs them as Dask tasks::

    plan = rangefuse.plan_tiles("scans.aln", "work", memory_limit="2GB", voxel=0.0005)
    for i in plan["tile_ids"]:
        rangefuse.run_tile(plan["plan"], i)
    rangefuse.merge_tiles(plan["plan"], "mesh.ply")

The compiled extension is the private module ``rangefuse._rangefuse``; this package
re-exports its public names unchanged (``rangefuse.load is rangefuse._rangefuse.load``).
"""

from rangefuse._rangefuse import (
    EmptyScanError,
    FormatError,
    Mesh,
    MissingScanError,
    ParameterError,
    RangefuseError,
    RangefuseWarning,
    RangeMap,
    ScanNotFoundError,
    ScanReadError,
    ScanSet,
    SimulationError,
    TransformError,
    UnsupportedInputError,
    UnsupportedOutputError,
    __version__,
    align,
    compare,
    compute_weights,
    info,
    load,
    merge_tiles,
    perturb,
    plan_tiles,
    reconstruct,
    render,
    run_tile,
    simulate,
)

from typing import Callable


def _tqdm_progress() -> Callable[[str, int, int], None]:
    """The callback behind ``progress=True``: one tqdm bar per stage (``tqdm.auto``, so a
    widget in notebooks and text in a terminal), closed when the stage ends."""
    try:
        from tqdm.auto import tqdm
    except ImportError as e:  # pragma: no cover - tqdm is a test dependency
        raise ImportError(
            "progress=True needs tqdm (pip install tqdm); "
            "or pass a callable receiving (stage, done, total)"
        ) from e
    state: dict = {"bar": None, "stage": None}

    def callback(stage: str, done: int, total: int) -> None:
        bar = state["bar"]
        if bar is None or state["stage"] != stage:
            if bar is not None:
                bar.close()
            bar = tqdm(total=total, desc=stage, leave=False)
            state["bar"], state["stage"] = bar, stage
        bar.update(max(0, done - bar.n))
        if done >= total:
            bar.close()
            state["bar"] = None

    return callback


__all__ = [
    "EmptyScanError",
    "FormatError",
    "Mesh",
    "MissingScanError",
    "ParameterError",
    "RangeMap",
    "RangefuseError",
    "RangefuseWarning",
    "ScanNotFoundError",
    "ScanReadError",
    "ScanSet",
    "SimulationError",
    "TransformError",
    "UnsupportedInputError",
    "UnsupportedOutputError",
    "__version__",
    "align",
    "compare",
    "compute_weights",
    "info",
    "load",
    "merge_tiles",
    "perturb",
    "plan_tiles",
    "reconstruct",
    "render",
    "run_tile",
    "simulate",
]
