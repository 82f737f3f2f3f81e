"""Each core LoadError variant maps onto its own Python exception (io/error.rs)."""

from __future__ import annotations

import errno
import os
import warnings

import pytest

import rangefuse
from rangefuse import (
    EmptyScanError,
    FormatError,
    MissingScanError,
    RangefuseError,
    RangefuseWarning,
    ScanNotFoundError,
    ScanReadError,
    TransformError,
    UnsupportedInputError,
)


@pytest.mark.parametrize(
    "cls, builtin",
    [
        (FormatError, ValueError),
        (TransformError, ValueError),
        (EmptyScanError, ValueError),
        (UnsupportedInputError, ValueError),
        (MissingScanError, FileNotFoundError),
        (ScanReadError, OSError),
        (ScanNotFoundError, FileNotFoundError),
    ],
)
def test_hierarchy(cls, builtin):
    assert issubclass(cls, RangefuseError)
    assert issubclass(cls, builtin)
    assert issubclass(RangefuseError, Exception)
    assert issubclass(RangefuseWarning, UserWarning)


def test_truncated_binary_file_is_a_format_error_naming_the_file(tmp_path, ply, plane_points):
    p = ply(tmp_path / "cut_short.ply", plane_points(10), binary=True)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) - 50])
    with pytest.raises(FormatError, match="cut_short.ply") as e:
        rangefuse.load(p)
    assert "truncated" in str(e.value)
    assert "\n" not in str(e.value)
    assert isinstance(e.value, ValueError)


def test_truncated_ascii_file_is_a_format_error(tmp_path, ply, plane_points):
    p = ply(tmp_path / "short.ply", plane_points(4))
    lines = p.read_text().splitlines()
    p.write_text("\n".join(lines[:-3]) + "\n")
    with pytest.raises(FormatError, match="short.ply"):
        rangefuse.load(p)


def test_bad_header_is_a_format_error(tmp_path):
    p = tmp_path / "nonsense.ply"
    p.write_text("this is not a ply file\n")
    with pytest.raises(FormatError, match="nonsense.ply"):
        rangefuse.load(p)


def test_missing_scan_in_conf(tmp_path, ply, plane_points):
    ply(tmp_path / "a.ply", plane_points())
    conf = tmp_path / "campaign.conf"
    conf.write_text("bmesh a.ply 0 0 0 0 0 0 1\nbmesh gone.ply 0 0 0 0 0 0 1\n")
    with pytest.raises(MissingScanError) as e:
        rangefuse.load(conf)
    msg = str(e.value)
    assert "campaign.conf" in msg and "line 2" in msg and "gone.ply" in msg
    assert isinstance(e.value, FileNotFoundError)


def test_missing_input_file(tmp_path):
    with pytest.raises(ScanNotFoundError, match="nowhere.ply") as e:
        rangefuse.load(tmp_path / "nowhere.ply")
    assert isinstance(e.value, FileNotFoundError)
    assert isinstance(e.value, ScanReadError)
    assert e.value.errno == errno.ENOENT


def test_unreadable_path_is_an_os_error(tmp_path):
    d = tmp_path / "folder.ply"
    d.mkdir()
    with pytest.raises(ScanReadError, match="folder.ply") as e:
        rangefuse.load(d)
    assert isinstance(e.value, OSError)
    assert not isinstance(e.value, FileNotFoundError)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root reads any file")
def test_permission_denied_is_an_os_error(tmp_path, ply, plane_points):
    p = ply(tmp_path / "locked.ply", plane_points())
    p.chmod(0)
    try:
        with pytest.raises(ScanReadError) as e:
            rangefuse.load(p)
        assert e.value.errno == errno.EACCES
    finally:
        p.chmod(0o644)


def test_range_map_without_vertices_is_empty(tmp_path, ply):
    with pytest.raises(EmptyScanError, match="nothing.ply"):
        rangefuse.load(ply(tmp_path / "nothing.ply", []))


@pytest.mark.parametrize("binary", [False, True])
def test_all_nan_range_map_is_empty(tmp_path, ply, binary):
    nan = float("nan")
    p = ply(tmp_path / "void.ply", [[nan, 0, 0], [0, nan, 0], [0, 0, float("inf")]], binary=binary)
    with pytest.raises(EmptyScanError, match="3 NaN or infinite dropped"):
        rangefuse.load(p)


def test_unsupported_extension(tmp_path):
    p = tmp_path / "mesh.obj"
    p.write_text("v 0 0 0\n")
    with pytest.raises(UnsupportedInputError, match="mesh.obj"):
        rangefuse.load(p)


def test_no_input(tmp_path):
    with pytest.raises(UnsupportedInputError, match="no input"):
        rangefuse.load([])


def test_singular_matrix_in_aln(tmp_path, ply, plane_points):
    ply(tmp_path / "a.ply", plane_points())
    aln = tmp_path / "flat.aln"
    aln.write_text("1\na.ply\n#\n1 0 0 0\n0 1 0 0\n0 0 0 0\n0 0 0 1\n0\n")
    with pytest.raises(TransformError, match="flat.aln") as e:
        rangefuse.load(aln)
    assert "singular" in str(e.value)
    assert isinstance(e.value, ValueError)


def test_zero_quaternion_in_conf_is_a_transform_error(tmp_path, ply, plane_points):
    ply(tmp_path / "a.ply", plane_points())
    conf = tmp_path / "q.conf"
    conf.write_text("bmesh a.ply 0 0 0 0 0 0 0\n")
    with pytest.raises(TransformError, match="line 1"):
        rangefuse.load(conf)


def test_not_a_path_is_a_type_error():
    with pytest.raises(TypeError):
        rangefuse.load(3)
    with pytest.raises(TypeError):
        rangefuse.load(["a.ply", 3])


def test_bad_origin_is_a_value_error(tmp_path, ply, plane_points):
    p = ply(tmp_path / "a.ply", plane_points())
    with pytest.raises(ValueError):
        rangefuse.load(p, origin=(0.0, float("nan"), 0.0))


def test_warnings_can_be_turned_into_errors(tmp_path, ply):
    p = ply(tmp_path / "holes.ply", [[0, 0, 0], [float("nan"), 0, 0], [1, 0, 0], [0, 1, 0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error", RangefuseWarning)
        with pytest.raises(RangefuseWarning, match="dropped 1 samples"):
            rangefuse.load(p)


def test_errors_are_raised_with_pickleable_classes(tmp_path):
    import pickle

    try:
        rangefuse.load(tmp_path / "x.obj")
    except ScanNotFoundError as e:
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is ScanNotFoundError and str(back) == str(e)
    else:  # pragma: no cover
        pytest.fail("no error")
    err = FormatError("f.ply: line 3: bad")
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is FormatError and str(back) == str(err)


@pytest.fixture
def plane_scan(tmp_path, ply, plane_points):
    """A one-range-map scan set (the option errors come before any work)."""
    return rangefuse.load(ply(tmp_path / "plane.ply", plane_points(6)))


def _refused(call, message):
    with pytest.raises(rangefuse.ParameterError) as e:
        call()
    assert isinstance(e.value, ValueError)
    assert str(e.value) == message


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"misalign_fraction": 0.2}, "misalign_fraction needs adaptive=True"),
        ({"misalign_seed": 2}, "misalign_seed needs adaptive=True"),
        ({"misalign_neighbors": 16}, "misalign_neighbors needs adaptive=True"),
        ({"misalign_iterations": 2}, "misalign_iterations needs adaptive=True"),
        ({"kappa": 4.0}, "kappa needs adaptive=True"),
        ({"max_support": 3.0}, "max_support needs adaptive=True"),
        ({"adaptive": False, "kappa": 4.0}, "kappa needs adaptive=True"),
        ({"sigma_r": 0.4}, "sigma_r needs operator='rimls'"),
        ({"sigma_n": 0.5}, "sigma_n needs operator='rimls'"),
        ({"operator": "imls", "rimls_iterations": 2}, "rimls_iterations needs operator='rimls'"),
        ({"feature_angle": 40.0}, "feature_angle needs extractor='emc'"),
        ({"voxel": 0.01, "resolution": 100}, "voxel cannot be used with resolution"),
    ],
)
def test_reconstruct_keyword_without_effect_names_both(plane_scan, kwargs, message):
    _refused(lambda: rangefuse.reconstruct(plane_scan, **kwargs), message)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"misalignment": False, "misalign_fraction": 0.2},
         "misalign_fraction cannot be used with misalignment=False"),
        ({"misalignment": False, "misalign_seed": 2}, "misalign_seed cannot be used with misalignment=False"),
        ({"misalignment": False, "misalign_neighbors": 16},
         "misalign_neighbors cannot be used with misalignment=False"),
        ({"misalignment": False, "misalign_iterations": 2},
         "misalign_iterations cannot be used with misalignment=False"),
        ({"density_h": 3.0}, "density_h needs density='paper'"),
        ({"border": "topology", "border_threshold": 0.4},
         "border_threshold cannot be used with border='topology'"),
    ],
)
def test_weights_keyword_without_effect_names_both(plane_scan, kwargs, message):
    _refused(lambda: rangefuse.compute_weights(plane_scan, **kwargs), message)


def test_unknown_choice_is_a_parameter_error_naming_it(plane_scan):
    _refused(
        lambda: rangefuse.reconstruct(plane_scan, operator="poisson"),
        "parameter operator = 'poisson': expected 'surfel', 'imls', 'rimls' or 'auto'",
    )
