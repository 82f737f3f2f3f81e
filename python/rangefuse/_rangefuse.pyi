"""Type stubs of the compiled module ``rangefuse._rangefuse`` (re-exported by ``rangefuse``)."""

import os
from typing import Any, Callable, Iterator, Literal, Sequence, TypedDict, Union, final, overload

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "__version__",
    "load",
    "compute_weights",
    "reconstruct",
    "perturb",
    "align",
    "simulate",
    "compare",
    "info",
    "render",
    "plan_tiles",
    "run_tile",
    "merge_tiles",
    "_run_cli",
    "_cli_options",
    "_option_names",
    "_tiled_options",
    "_plan_start",
    "_plan_range_map",
    "_plan_finish",
    "Mesh",
    "ScanSet",
    "RangeMap",
    "RangefuseError",
    "RangefuseWarning",
    "FormatError",
    "TransformError",
    "ParameterError",
    "EmptyScanError",
    "UnsupportedInputError",
    "UnsupportedOutputError",
    "MissingScanError",
    "ScanReadError",
    "ScanNotFoundError",
    "SimulationError",
]

__version__: str

_StrPath = Union[str, "os.PathLike[str]"]
# A mesh argument: a path (.ply, .off, .obj), a Mesh or a (vertices, faces) pair of arrays.
_MeshArg = Union[_StrPath, "Mesh", tuple[Any, Any], Sequence[Any]]
# progress=: True draws tqdm bars (tqdm.auto, widgets in notebooks); a callable receives
# (stage, done, total) from time to time and at the start and end of every stage.
_Progress = Union[bool, Callable[[str, int, int], object], None]

def load(
    path_or_paths: Union[_StrPath, Sequence[_StrPath]],
    *,
    origin: Union[tuple[float, float, float], Sequence[float], None] = None,
    normals: bool = True,
    threads: Union[int, None] = None,
) -> ScanSet:
    """Loads range maps from scan files (PLY, E57, PTX, LAS/LAZ, XYZ/PTS) and
    alignment files (``.conf``, ``.aln``, MeshLab ``.mlp``).

    ``path_or_paths``: one path or a sequence of paths, in any mix of kinds. A file's
    kind comes from its extension, checked against its content. Files holding several
    scans (E57, PTX, PTS) give one range map per scan, placed by its pose.
    ``origin``: world position subtracted from every stored coordinate (default:
    chosen from the data, zero unless it lies far from zero).
    ``normals``: give every range map unit normals (from the file, the grid, the faces,
    else PCA); with False, range maps keep only the normals of their files.
    ``threads``: worker threads (0: one per core; None: the shared pool).

    The GIL is released while reading and estimating. Problems that did not stop the
    load are emitted as ``RangefuseWarning`` and kept in ``ScanSet.warnings``.

    Raises a ``RangefuseError`` subclass naming the file (and line or element).
    """

class _Timings(TypedDict):
    graph: float
    geodesic: float
    sampling: float

class _RangeMapWeightsOptional(TypedDict, total=False):
    """The keys of ``_RangeMapWeights`` present only sometimes (``typing.NotRequired``
    needs Python 3.11; ``total=False`` on a base class says the same on 3.9)."""

    misalignment: NDArray[np.float32]

class _RangeMapWeights(_RangeMapWeightsOptional):
    """Weights of one range map, as returned by ``compute_weights``."""

    border_probability: NDArray[np.float32]
    is_border: NDArray[np.bool_]
    geodesic: NDArray[np.float32]
    geodesic_weight: NDArray[np.float32]
    sampling_quality: NDArray[np.float32]
    density_weight: NDArray[np.float32]
    weight: NDArray[np.float32]
    spacing: float
    blend: float
    topological_border: bool
    timings: _Timings

def compute_weights(
    scanset: ScanSet,
    *,
    k: Union[int, None] = None,
    epsilon: Union[float, None] = None,
    border: Literal["auto", "topology", "points"] = "auto",
    border_threshold: Union[float, None] = None,
    coherence: bool = True,
    depth_jump: Union[float, None] = None,
    blend: Union[float, None] = None,
    blend_world: Union[float, None] = None,
    floor: Union[float, None] = None,
    density: Literal["paper", "area", "none"] = "area",
    density_h: Union[float, None] = None,
    confidence: bool = True,
    misalignment: bool = True,
    misalign_fraction: Union[float, None] = None,
    misalign_seed: Union[int, None] = None,
    misalign_neighbors: Union[int, None] = None,
    misalign_iterations: Union[int, None] = None,
    threads: Union[int, None] = None,
    progress: _Progress = None,
    output: Union[_StrPath, None] = None,
    color: Literal["weight", "geodesic", "sampling", "border", "misalignment"] = "weight",
) -> list[_RangeMapWeights]:
    """Per-sample weights of every range map (border, geodesic distance, sampling quality).

    Lengths are in sample spacings unless named ``_world``. Unset parameters take the
    library's defaults (k 16, epsilon 2, border_threshold 0.5, depth_jump 4, blend 8,
    floor 1e-3, density_h 2). Returns one dict per range map, in order; ``geodesic`` is
    +inf where a range map has no border. With ``misalignment`` (the default) each dict
    also holds the global misalignment measure (world units) of its samples (fraction
    0.1, seed 0, neighbors 32, iterations 3). The GIL is released while computing. ``progress``: True for tqdm
    bars, or a callable receiving ``(stage, done, total)``.

    Raises ``ParameterError`` for out-of-range parameters.
    """

@final
class Mesh:
    """A triangle mesh; arrays are fresh copies on each access."""

    @property
    def vertices(self) -> NDArray[np.float64]:
        """float64 ``(n, 3)`` vertex positions, world coordinates."""
    @property
    def faces(self) -> NDArray[np.uint32]:
        """uint32 ``(m, 3)`` triangles, counter-clockwise seen from outside."""
    @property
    def normals(self) -> NDArray[np.float32]:
        """float32 ``(n, 3)`` unit vertex normals from the MLS field."""
    @property
    def quality(self) -> NDArray[np.float32]:
        """float32 ``(n,)`` sum of kernel weights at each vertex (a confidence)."""
    @property
    def colors(self) -> Union[NDArray[np.uint8], None]:
        """uint8 ``(n, 3)`` RGB vertex colours blended from the samples, or None."""
    def save(self, path: _StrPath, *, ascii: bool = False) -> None:
        """Writes the mesh in the format of the extension (any case): ``.ply`` (binary
        with normals and quality; ``ascii=True`` for ASCII PLY), ``.obj`` (with
        normals), ``.stl`` (binary), ``.off``, ``.glb`` (glTF binary with normals);
        complete or not at all. Raises :class:`UnsupportedOutputError` for another
        extension and :class:`ParameterError` for ``ascii=True`` with another format,
        both before writing anything; ``OSError`` when the file cannot be written."""
    def __len__(self) -> int: ...

@overload
def reconstruct(
    scanset: ScanSet,
    *,
    voxel: Union[float, None] = None,
    resolution: Union[int, None] = None,
    smoothing: Union[float, Literal["auto"], None] = None,
    operator: Literal["surfel", "imls", "rimls", "auto"] = "surfel",
    weights: Literal["all", "geodesic", "sampling", "none"] = "all",
    min_quality: Union[float, None] = None,
    support: Union[float, None] = None,
    adaptive: bool = False,
    kappa: Union[float, None] = None,
    max_support: Union[float, None] = None,
    misalign_fraction: Union[float, None] = None,
    misalign_seed: Union[int, None] = None,
    misalign_neighbors: Union[int, None] = None,
    misalign_iterations: Union[int, None] = None,
    threads: Union[int, None] = None,
    extractor: Literal["mc", "emc", "auto"] = "mc",
    feature_angle: Union[float, None] = None,
    sigma_r: Union[float, None] = None,
    sigma_n: Union[float, None] = None,
    rimls_iterations: Union[int, None] = None,
    feature_spread: Union[float, None] = None,
    feature_split: Union[float, None] = None,
    feature_residual: Union[float, None] = None,
    feature_dilation: Union[int, None] = None,
    align: Literal["off", "auto", "on"] = "auto",
    border: Union[Literal["auto", "topology", "points"], None] = None,
    k: Union[int, None] = None,
    epsilon: Union[float, None] = None,
    border_threshold: Union[float, None] = None,
    coherence: Union[bool, None] = None,
    depth_jump: Union[float, None] = None,
    blend: Union[float, None] = None,
    blend_world: Union[float, None] = None,
    floor: Union[float, None] = None,
    density: Union[Literal["paper", "area", "none"], None] = None,
    density_h: Union[float, None] = None,
    confidence: Union[bool, None] = None,
    trim: Union[float, None] = None,
    min_component: Union[float, None] = None,
    target_faces: Union[int, None] = None,
    align_rounds: Union[int, None] = None,
    align_samples: Union[int, None] = None,
    max_motion: Union[float, None] = None,
    align_max_distance: Union[float, None] = None,
    min_overlap: Union[float, None] = None,
    align_min_weight: Union[float, None] = None,
    fixed: Union[int, None] = None,
    align_seed: Union[int, None] = None,
    aligned_poses: Union[_StrPath, None] = None,
    output: Union[_StrPath, None] = None,
    ascii: bool = False,
    report: Union[_StrPath, None] = None,
    reference: Union[_MeshArg, None] = None,
    color: Literal["auto", "rgb", "intensity", "none"] = "auto",
    progress: _Progress = None,
    return_report: Literal[False] = False,
) -> Mesh:
    """One mesh from the range maps through the weighted MLS surface and Marching Cubes.

    ``voxel`` (world units, default one median sample spacing) or ``resolution`` (cells
    along the longest side); ``smoothing``: support h in sample spacings, or
    ``"auto"`` (the default; 1.5 without an overlapping pair): from the scanner noise that overlapping range maps show once each pair
    is aligned on its own (the registration check, run with ``align="off"`` too; the
    report's ``"support"`` gives the estimated noise and the h chosen);
    ``adaptive``: per-sample radii ``clamp(kappa * m, h, max_support * h)`` from the
    misalignment measure m (kappa 6, max_support 2). Sharp features (in core and tiled):
    ``operator="rimls"`` (robust implicit MLS; ``sigma_r`` 0.5 support radii,
    ``sigma_n`` 0.75, ``rimls_iterations`` 4) and ``extractor="emc"`` (Extended Marching
    Cubes; ``feature_angle`` 30 degrees); ``operator="auto"`` and ``extractor="auto"``:
    those only where the samples' normals say there is an edge or a corner (their
    spread above ``feature_spread`` 0.03, a two-plane split leaving at most
    ``feature_split`` 0.15 of it within planes whose samples lie on them within
    ``feature_residual`` 0.2 support radii, dilated by ``feature_dilation`` 2 cells),
    surfel and Marching Cubes elsewhere; the report dict's ``"features"`` holds the
    counts. Raises ``ParameterError`` for out-of-range parameters. The GIL is released.
    ``align``: ``"auto"`` checks the registration against the range maps' own noise and
    refines it (on a copy) when overlapping range maps disagree clearly beyond it;
    ``"on"`` always refines, ``"off"`` never checks. ``return_report=True`` returns
    ``(Mesh, dict)``, the dict's ``"registration"`` holding the mode, the check's
    evidence and decision and the refinement's report, its ``"support"`` what
    ``smoothing="auto"`` measured and chose (``None`` otherwise).
    ``progress``: True draws a tqdm bar per stage; a callable receives ``(stage, done, total)``.
    The weights' parameters are those of :func:`compute_weights` (``None``: its default).
    The registration's are those of :func:`align` (``align_rounds``, ``align_samples``,
    ``max_motion``, ``align_max_distance``, ``min_overlap``, ``align_min_weight``,
    ``fixed``, ``align_seed``; not with ``align="off"``); ``aligned_poses`` also writes
    the poses the merge used (``.aln`` and ``.conf``). Outputs, as the command's flags,
    all checked before the work: ``output`` writes the mesh (``ascii=True``: ASCII
    PLY), ``report`` the self-contained HTML report of ``rangefuse reconstruct
    --report``, which compares the mesh with ``reference`` (a path, ``Mesh`` or
    ``(vertices, faces)``, world frame) when given. Clean-up, in order: ``trim``
    (percent: triangles with a vertex whose support is below that percentile of the mesh
    vertices' go; not with ``min_quality``), ``min_component`` (pieces of less than that
    fraction of the largest's area go), ``target_faces`` (quadric-error simplification
    to that many triangles, boundaries kept, manifold); the report's ``"cleanup"`` says
    what each did (``None`` for a step not run).
    """

@overload
def reconstruct(
    scanset: ScanSet,
    *,
    voxel: Union[float, None] = None,
    resolution: Union[int, None] = None,
    smoothing: Union[float, Literal["auto"], None] = None,
    operator: Literal["surfel", "imls", "rimls", "auto"] = "surfel",
    weights: Literal["all", "geodesic", "sampling", "none"] = "all",
    min_quality: Union[float, None] = None,
    support: Union[float, None] = None,
    adaptive: bool = False,
    kappa: Union[float, None] = None,
    max_support: Union[float, None] = None,
    misalign_fraction: Union[float, None] = None,
    misalign_seed: Union[int, None] = None,
    misalign_neighbors: Union[int, None] = None,
    misalign_iterations: Union[int, None] = None,
    threads: Union[int, None] = None,
    extractor: Literal["mc", "emc", "auto"] = "mc",
    feature_angle: Union[float, None] = None,
    sigma_r: Union[float, None] = None,
    sigma_n: Union[float, None] = None,
    rimls_iterations: Union[int, None] = None,
    feature_spread: Union[float, None] = None,
    feature_split: Union[float, None] = None,
    feature_residual: Union[float, None] = None,
    feature_dilation: Union[int, None] = None,
    align: Literal["off", "auto", "on"] = "auto",
    border: Union[Literal["auto", "topology", "points"], None] = None,
    k: Union[int, None] = None,
    epsilon: Union[float, None] = None,
    border_threshold: Union[float, None] = None,
    coherence: Union[bool, None] = None,
    depth_jump: Union[float, None] = None,
    blend: Union[float, None] = None,
    blend_world: Union[float, None] = None,
    floor: Union[float, None] = None,
    density: Union[Literal["paper", "area", "none"], None] = None,
    density_h: Union[float, None] = None,
    confidence: Union[bool, None] = None,
    trim: Union[float, None] = None,
    min_component: Union[float, None] = None,
    target_faces: Union[int, None] = None,
    align_rounds: Union[int, None] = None,
    align_samples: Union[int, None] = None,
    max_motion: Union[float, None] = None,
    align_max_distance: Union[float, None] = None,
    min_overlap: Union[float, None] = None,
    align_min_weight: Union[float, None] = None,
    fixed: Union[int, None] = None,
    align_seed: Union[int, None] = None,
    aligned_poses: Union[_StrPath, None] = None,
    output: Union[_StrPath, None] = None,
    ascii: bool = False,
    report: Union[_StrPath, None] = None,
    reference: Union[_MeshArg, None] = None,
    color: Literal["auto", "rgb", "intensity", "none"] = "auto",
    progress: _Progress = None,
    return_report: Literal[True],
) -> tuple[Mesh, dict[str, Any]]: ...

def perturb(
    scanset: ScanSet,
    *,
    rotation: float,
    translation: float,
    seed: int = 0,
    keep_first: bool = False,
) -> ScanSet:
    """A copy with every range map moved by ``rotation`` degrees about its centroid and
    ``translation`` world units (axis and direction seeded); with ``keep_first`` the
    first range map stays where it is (the reference :func:`align` holds fixed).
    Raises ``ParameterError``.
    """

@overload
def align(
    scanset: ScanSet,
    *,
    align_rounds: Union[int, None] = None,
    align_samples: Union[int, None] = None,
    max_motion: Union[float, None] = None,
    align_max_distance: Union[float, None] = None,
    min_overlap: Union[float, None] = None,
    align_min_weight: Union[float, None] = None,
    fixed: Union[int, None] = None,
    align_seed: Union[int, None] = None,
    threads: Union[int, None] = None,
    return_report: Literal[False] = False,
) -> ScanSet:
    """A copy of ``scanset`` with its poses refined, as ``rangefuse align`` does (robust
    pairwise ICP, then a global solve; range map ``fixed`` stays put). Parameters named
    as the command's flags, lengths in sample spacings: ``align_rounds`` (3),
    ``align_samples`` (4000), ``max_motion`` (6), ``align_max_distance`` (8),
    ``min_overlap`` (0.05), ``align_min_weight`` (0.5), ``fixed`` (0), ``align_seed``
    (1). ``return_report=True`` returns ``(ScanSet, dict)``, the dict as ``rangefuse
    align --json`` prints it. Raises ``ParameterError`` or ``UnsupportedInputError``.
    """
@overload
def align(
    scanset: ScanSet,
    *,
    align_rounds: Union[int, None] = None,
    align_samples: Union[int, None] = None,
    max_motion: Union[float, None] = None,
    align_max_distance: Union[float, None] = None,
    min_overlap: Union[float, None] = None,
    align_min_weight: Union[float, None] = None,
    fixed: Union[int, None] = None,
    align_seed: Union[int, None] = None,
    threads: Union[int, None] = None,
    return_report: Literal[True],
) -> tuple[ScanSet, dict[str, Any]]: ...

def simulate(
    mesh: _MeshArg,
    output: _StrPath,
    *,
    views: Union[int, None] = None,
    layout: Literal["sphere", "turntable"] = "sphere",
    viewpoints: Union[_StrPath, Sequence[Sequence[float]], None] = None,
    elevation: Union[float, None] = None,
    top: Union[int, None] = None,
    top_elevation: Union[float, None] = None,
    up: Union[str, Sequence[float], None] = None,
    width: Union[int, None] = None,
    height: Union[int, None] = None,
    fov: Union[float, None] = None,
    distance: Union[float, None] = None,
    noise: Union[float, None] = None,
    noise_distance_power: Union[float, None] = None,
    noise_grazing: Union[float, None] = None,
    max_angle: Union[float, None] = None,
    discontinuity: Union[float, None] = None,
    discontinuity_width: Union[int, None] = None,
    rotation: Union[float, None] = None,
    translation: Union[float, None] = None,
    anchor: bool = True,
    resolution_spread: Union[float, None] = None,
    noise_spread: Union[float, None] = None,
    outliers: Union[float, None] = None,
    outlier_range: Union[float, None] = None,
    scale: Union[float, None] = None,
    seed: Union[int, None] = None,
    threads: Union[int, None] = None,
    progress: _Progress = None,
) -> dict[str, Any]:
    """Scans ``mesh`` with the virtual range scanner into the folder ``output``.

    ``mesh``: a path (.ply, .off, .obj), a ``Mesh`` or a ``(vertices, faces)`` pair of
    arrays. Writes one PLY range map per view (samples in the scanner's frame, with the
    ``range_grid``), ``scans.conf`` / ``scans.aln`` (registered poses: true pose with the
    injected misalignment), ``true_poses.conf``, ``truth.ply`` and ``simulation.json``.
    Returns the content of ``simulation.json`` as a dict, plus ``folder``.

    Unset parameters take the library's defaults (lengths in the mesh's units, D the
    bounding box diagonal): views 10, layout sphere, elevation 15, top 2, top_elevation
    60, up "y", 640 x 480, fov 40 degrees, distance: the mesh just fits, noise 1e-4 D,
    noise_distance_power 0, noise_grazing 0, max_angle 75, discontinuity 8,
    discontinuity_width 1, rotation 0.02 degrees, translation 1e-4 D, resolution_spread
    0, noise_spread 1 (each view's noise times ``F ** (u - 0.5)``, u uniform per view),
    outliers 0, outlier_range 0.02 D, scale 1, seed 0; ``anchor=False`` misaligns the
    first view too (``--no-anchor``). ``viewpoints``: a file or rows
    of 3, 6 or 9 numbers (position [target [up]]), overriding ``layout`` and ``views``.

    Raises ``ParameterError``, ``FormatError``, ``ScanNotFoundError``,
    ``UnsupportedInputError``, ``SimulationError`` (no triangle, or a view sees
    nothing) or ``OSError`` (the folder cannot be written). The GIL is released.
    """

@overload
def compare(
    mesh: _MeshArg,
    reference: _MeshArg,
    *,
    samples: Union[int, None] = None,
    vertices: bool = False,
    threshold: Union[float, None] = None,
    seed: Union[int, None] = None,
    rigid: bool = False,
    distances: Union[_StrPath, None] = None,
    ascii: bool = False,
    threads: Union[int, None] = None,
    return_distances: Literal[False] = False,
) -> dict[str, Any]:
    """Scores ``mesh`` against ``reference`` (paths, ``Mesh`` objects or
    ``(vertices, faces)`` pairs, in the same frame), as ``rangefuse compare --json``.

    Keys: ``accuracy`` and ``completeness`` (``mean``, ``median``, ``p90``, ``p95``,
    ``p99``, ``max``, ``count``, ``within_threshold`` and the same under ``relative``,
    divided by ``reference_diagonal``), ``chamfer``, ``hausdorff``, ``relative``,
    ``normal_consistency``, ``fscore`` (``threshold``, ``precision``, ``recall``,
    ``fscore``), ``topology`` of ``mesh`` (``vertices``, ``faces``, ``boundary_loops``,
    ``non_manifold_edges``, ``components``, ``euler_characteristic``, ...), ``samples``,
    ``vertices``, ``seed``. Defaults: 200000 area-uniform samples per side
    (``vertices=True``: the mesh vertices too), threshold 1 % of
    the diagonal. ``rigid=True`` scores the mesh after moving it rigidly onto the
    reference (ICP), reported under ``rigid_fit``. ``distances``: also write the mesh
    with each vertex's distance to the reference (PLY property ``distance`` and
    colours, ``ascii=True`` for ASCII PLY; colours in OBJ, OFF, GLB), as
    ``--distances``. ``return_distances=True`` returns ``(dict, distances)``: the float64
    distance of each vertex of ``mesh`` to ``reference``, an error map. Raises
    ``ParameterError``, ``FormatError``, ``ScanNotFoundError``,
    ``UnsupportedInputError`` or ``SimulationError``. The GIL is released.
    """
@overload
def compare(
    mesh: _MeshArg,
    reference: _MeshArg,
    *,
    samples: Union[int, None] = None,
    vertices: bool = False,
    threshold: Union[float, None] = None,
    seed: Union[int, None] = None,
    rigid: bool = False,
    distances: Union[_StrPath, None] = None,
    ascii: bool = False,
    threads: Union[int, None] = None,
    return_distances: Literal[True],
) -> tuple[dict[str, Any], NDArray[np.float64]]: ...

@final
class ScanSet:
    """The range maps of one object, in input order (a sequence of ``RangeMap``).

    Coordinates are stored as float32 relative to ``origin`` (world = stored + origin),
    so that data far from zero keeps sub-millimetre precision.
    """

    @property
    def range_maps(self) -> list[RangeMap]:
        """The range maps, in input order."""
    @property
    def origin(self) -> tuple[float, float, float]:
        """World position of the stored frame's zero: world = stored + origin."""
    @property
    def num_samples(self) -> int:
        """Total number of samples over all range maps."""
    @property
    def bounds(self) -> NDArray[np.float64]:
        """World-frame bounding box of all samples: float64 ``(2, 3)``, rows ``[min, max]``."""
    @property
    def warnings(self) -> list[str]:
        """Problems found while loading that did not stop it, one line each."""
    def __len__(self) -> int:
        """Number of range maps."""
    def __getitem__(self, index: int, /) -> RangeMap:
        """The range map at ``index`` (negative counts from the end)."""
    def __iter__(self) -> Iterator[RangeMap]: ...
    @staticmethod
    def from_arrays(
        scans: Sequence[dict[str, Any]],
        *,
        origin: Union[tuple[float, float, float], Sequence[float], None] = None,
        normals: bool = True,
    ) -> ScanSet:
        """A scan set of range maps given as numpy arrays, one dict per range map:
        ``points`` (``(n, 3)`` or ``(rows, columns, 3)``), and optionally ``normals``,
        ``confidence``, ``intensity``, ``colors`` (RGB 0 to 255, shaped as the points),
        ``pose`` (4 x 4), ``viewpoint`` (3,) and ``name``."""
    def save_alignment(self, path: _StrPath) -> None:
        """Writes the range maps' poses to ``path`` (``.aln`` or ``.conf``), complete or
        not at all, with the entry that reloads each where it is (``file#k`` for scan
        ``k`` of a file of several)."""

@final
class RangeMap:
    """One scan: its samples in the scan set's frame, and what is known of its structure.

    Array attributes are fresh copies on each access (changing one does not change the
    scan set). Positions are relative to the owning scan set's ``origin``;
    ``world_points()`` adds it back.
    """

    @property
    def name(self) -> str:
        """Name (the file stem)."""
    @property
    def path(self) -> Union[str, None]:
        """File it was read from, or None."""
    @property
    def points(self) -> NDArray[np.float32]:
        """float32 ``(n, 3)`` sample positions, relative to the scan set's ``origin``."""
    def world_points(self) -> NDArray[np.float64]:
        """float64 ``(n, 3)`` sample positions in world coordinates (``points + origin``)."""
    @property
    def normals(self) -> Union[NDArray[np.float32], None]:
        """float32 ``(n, 3)`` unit normals, or None when the range map has none."""
    @property
    def normal_source(self) -> str:
        """Where the normals came from: ``"none"``, ``"file"``, ``"grid"``, ``"faces"``,
        ``"pca+viewpoint"`` or ``"pca+propagation"``."""
    @property
    def grid_shape(self) -> Union[tuple[int, int], None]:
        """``(height, width)`` of the range grid, or None when the file has none."""
    @property
    def grid(self) -> Union[NDArray[np.int64], None]:
        """int64 ``(height, width)`` range grid: each cell's sample index, -1 in holes;
        None when the file has no grid."""
    @property
    def faces(self) -> NDArray[np.uint32]:
        """uint32 ``(f, 3)`` triangles of a triangulated range map (``(0, 3)`` when none)."""
    @property
    def transform(self) -> NDArray[np.float64]:
        """float64 ``(4, 4)`` scan-to-world transform applied at load time
        (``p_world = M @ [p_scan, 1]``)."""
    @property
    def confidence(self) -> Union[NDArray[np.float32], None]:
        """float32 ``(n,)`` scanner confidence (the ``confidence`` attribute, else
        ``quality``), or None."""
    @property
    def colors(self) -> Union[NDArray[np.uint8], None]:
        """uint8 ``(n, 3)`` RGB per sample from the file, or None."""
    @property
    def attributes(self) -> dict[str, NDArray[np.float32]]:
        """Per-sample scalars of the file (``confidence``, ``quality``, ``intensity``):
        name to float32 ``(n,)`` array."""
    @property
    def dropped_nonfinite(self) -> int:
        """Samples dropped at load time for NaN or infinite coordinates."""
    def __len__(self) -> int:
        """Number of samples."""

class RangefuseError(Exception):
    """Base class of every error raised by rangefuse."""

class FormatError(RangefuseError, ValueError):
    """A file's content does not follow its format; names the file and line or element."""

class ParameterError(RangefuseError, ValueError):
    """A parameter is out of its range; names the parameter, its value and what is allowed."""

class TransformError(RangefuseError, ValueError):
    """A transform cannot place a range map (singular, not affine, not finite)."""

class EmptyScanError(RangefuseError, ValueError):
    """A range map has no usable sample (none at all, or all NaN or infinite)."""

class UnsupportedInputError(RangefuseError, ValueError):
    """An input's kind is known neither by its extension nor by its content, or no
    input was given."""

class UnsupportedOutputError(RangefuseError, ValueError):
    """A mesh output's extension names no format rangefuse writes (expected .ply,
    .obj, .stl, .off or .glb, any case). Raised before anything is written."""

class MissingScanError(RangefuseError, FileNotFoundError):
    """An alignment file (.conf, .aln, .mlp) names a scan that does not exist."""

class ScanReadError(RangefuseError, OSError):
    """A file could not be opened or read; ``errno`` is set when the OS gave one."""

class ScanNotFoundError(ScanReadError, FileNotFoundError):
    """An input file given to ``load`` does not exist."""

class SimulationError(RangefuseError, ValueError):
    """A simulation or comparison cannot run on this input: the mesh has no triangle,
    or a view sees nothing of it."""

class RangefuseWarning(UserWarning):
    """A problem found while loading that did not stop it (one line, naming the file)."""

def info(
    scanset: ScanSet, *, spacing: bool = True, threads: Union[int, None] = None
) -> dict[str, Any]:
    """What ``scanset`` holds, as ``rangefuse info`` prints it: ``"range_maps"`` (one dict
    each: name, path, samples, grid, normals, confidence, bounds, spacing, transform,
    ...) and the union's ``samples``, ``bounds``, ``diagonal``, ``spacing``, ``origin``."""

def render(
    input: Union[_StrPath, Mesh, ScanSet, RangeMap, tuple[Any, Any], Sequence[Any]],
    *,
    output: Union[_StrPath, None] = None,
    attribute: Union[str, None] = None,
    view: str = "front",
    views: int = 1,
    size: Union[str, int, tuple[int, int], None] = None,
    shading: Literal["smooth", "flat"] = "smooth",
    points: bool = False,
    point_size: Union[float, None] = None,
    range: Union[str, tuple[float, float], Sequence[float], None] = None,
    ramp: Union[Literal["viridis", "grey"], None] = None,
    supersample: int = 2,
    up: Union[str, Sequence[float], None] = None,
    legend: bool = True,
    threads: Union[int, None] = None,
) -> NDArray[np.uint8]:
    """The picture ``rangefuse render`` draws, as a uint8 ``(height, width, 3)`` RGB
    array (rows from the top); with ``output``, also written there as a PNG.

    ``input``: a path (PLY, OFF, OBJ), a ``Mesh`` (attribute ``quality``), a ``ScanSet``
    or ``RangeMap`` (samples splatted in world coordinates; attributes of their files),
    or a ``(vertices, faces)`` pair. Options as the command's flags: ``attribute``
    colours the picture through ``ramp`` (viridis, grey) over ``range`` (``(low, high)``;
    default 2nd to 98th percentile) with a legend (``legend=False``: none); ``view``
    (front, back, left, side, top, bottom or ``"azimuth,elevation"``), ``views`` (1 to
    64), ``size`` (``"WxH"``, one number or ``(width, height)``; default 1024 x 1024),
    ``shading``, ``points`` (a mesh's vertices as points), ``point_size`` (pixels),
    ``supersample`` (1 to 4), ``up`` (``"y"`` default, an axis name or 3 numbers).
    Raises ``ParameterError``, the load errors for a file, ``OSError`` for the PNG.
    """

# A reconstruction option's value, as plan_tiles and rangefuse.distributed.reconstruct
# take them (**options, by the names of reconstruct's keywords; None leaves it unset).
_OptionValue = Union[str, float, int, bool, None]

class _TilePlan(TypedDict):
    """What :func:`plan_tiles` returns."""

    plan: str
    work_dir: str
    tiles: int
    tile_ids: list[int]
    tile_samples: list[int]
    fingerprint: int
    reused: bool
    samples: int
    range_maps: int
    spacing: float
    voxel: float
    h: float
    tile_bricks: int
    tile_size: float
    halo: float
    estimated_bytes: int
    warnings: list[str]
    stages: dict[str, float]
    # The registration step: mode, decision, motions, dropped pairs, and "run" (the
    # check's and the refinement's reports) when the plan ran it now.
    registration: dict[str, Any]
    # With adaptive=True, the misalignment measure's figures (measured, spread,
    # from_leaf, from_nearest; blocks, retried, largest: the boxes the plan computed
    # it in; h_max, the largest radius); else None.
    misalignment: Union[dict[str, Any], None]

class _TileResult(TypedDict):
    """What :func:`run_tile` returns."""

    index: int
    reused: bool
    replaced: Union[str, None]
    samples: int
    vertices: int
    triangles: int
    seconds: float

class _MergeResult(TypedDict):
    """What :func:`merge_tiles` returns."""

    output: str
    vertices: int
    triangles: int
    tiles: int
    seam_vertices: int
    mismatched: int
    features: int
    seam_features: int
    seconds: float

def plan_tiles(
    inputs: Union[_StrPath, Sequence[_StrPath]],
    work_dir: _StrPath,
    *,
    memory_limit: Union[str, int, None] = None,
    tile_bricks: Union[int, None] = None,
    threads: Union[int, None] = None,
    **options: _OptionValue,
) -> _TilePlan:
    """Makes the tiled path's plan of ``inputs`` in ``work_dir`` (``rangefuse plan``):
    each range map streamed into the tiles' sample files, then ``plan.txt``; a plan
    already there from the same inputs and parameters is reused (``"reused": True``).

    ``memory_limit``: the budget of one tile, which must also hold each range map whole
    (``"2GB"``, ``"512MiB"`` or bytes; default ``"2GB"``); ``tile_bricks``: the tile edge
    in bricks of 8 cells instead of the largest that fits; ``threads``: worker threads.
    ``**options``: the reconstruction's options by the names :func:`reconstruct` takes
    (``align`` runs the registration step in the plan, on the spooled range maps,
    ``adaptive`` its misalignment measure); those the tiled path does not run
    (``min_component`` and ``target_faces``) raise :class:`ParameterError` before any
    work. Warnings are returned and emitted as
    :class:`RangefuseWarning`. The GIL is released.
    """

def run_tile(plan: _StrPath, index: int, *, threads: Union[int, None] = None) -> _TileResult:
    """Reconstructs tile ``index`` of ``plan`` (a work folder's plan.txt, or the folder)
    into its mesh file (``rangefuse tile``), or reuses the mesh an earlier run left when
    it verifies (``"reused": True``): idempotent. Raises :class:`ParameterError` for an
    index out of range. The GIL is released."""

def merge_tiles(
    plan: _StrPath, output: _StrPath, *, ascii: bool = False, threads: Union[int, None] = None
) -> _MergeResult:
    """Welds every tile of ``plan`` into the mesh ``output`` (``rangefuse merge``; format by
    extension). Binary PLY is streamed, the mesh never held in memory. Raises
    :class:`RangefuseError` when a tile is not done, :class:`UnsupportedOutputError`
    for another extension (before any work). The GIL is released."""

def _option_names() -> list[str]:
    """The reconstruction options' names, in the options builder's canonical order."""

def _tiled_options(
    *,
    output: Union[_StrPath, None] = None,
    ascii: bool = False,
    memory_limit: Union[str, int, None] = None,
    tile_bricks: Union[int, None] = None,
    **options: _OptionValue,
) -> dict[str, Any]:
    """Checks a tiled run's options and output before any task; returns the settings
    the plan steps take."""

def _plan_start(
    inputs: Union[_StrPath, Sequence[_StrPath]],
    work_dir: _StrPath,
    settings: dict[str, Any],
    *,
    threads: Union[int, None] = None,
) -> dict[str, Any]:
    """The plan's first step (reuse check, bounds, frame origin): the dict the other
    steps take, ``"reused"`` holding :func:`plan_tiles`'s dict for a plan already there."""

def _plan_range_map(
    start: dict[str, Any], index: int, *, threads: Union[int, None] = None
) -> dict[str, Any]:
    """One range map's pass of the plan (read, normals, weights, spooled)."""

def _plan_finish(
    start: dict[str, Any], maps: list[dict[str, Any]], *, threads: Union[int, None] = None
) -> _TilePlan:
    """The plan's last step, once every range map's pass is done."""

def _cli_options(command: str) -> list[dict[str, Any]]:
    """The command line's arguments of ``command``, from its clap definition: dicts with
    ``name``, ``short``, ``positional``, ``flag`` and ``global`` (for the parity test)."""

def _run_cli(argv: Sequence[str]) -> int:
    """Runs the command line with ``argv`` (program name first): the ``rangefuse``
    console script's entry point."""
