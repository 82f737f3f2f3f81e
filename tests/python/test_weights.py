"""rangefuse.compute_weights and the PLYs of `rangefuse weights`, read back with plyfile."""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import rangefuse

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "data" / "bunny" / "bun.conf"
PROPERTIES = [
    "border_probability",
    "is_border",
    "geodesic",
    "geodesic_weight",
    "sampling_quality",
    "density_weight",
    "weight",
]


@pytest.fixture(scope="module")
def bunny() -> rangefuse.ScanSet:
    return rangefuse.load(DEMO)


def test_compute_weights_on_the_bunny(bunny: rangefuse.ScanSet) -> None:
    ws = rangefuse.compute_weights(bunny)
    assert len(ws) == 10
    for rm, w in zip(bunny, ws):
        n = len(rm)
        for key in ("border_probability", "geodesic", "geodesic_weight", "sampling_quality", "weight"):
            assert w[key].shape == (n,) and w[key].dtype == np.float32, key
        assert w["is_border"].dtype == np.bool_
        assert w["topological_border"] is True
        nb = int(w["is_border"].sum())
        assert 0.02 * n < nb < 0.15 * n
        assert np.all(w["geodesic"][w["is_border"]] == 0.0)
        assert np.all(w["geodesic_weight"][w["is_border"]] == pytest.approx(1e-3))
        assert np.all(np.isfinite(w["weight"])) and np.all(w["weight"] > 0)
        # Spacing of the bunny scans: about half a millimetre; blend 8 spacings.
        assert 0.0003 < w["spacing"] < 0.0008
        assert w["blend"] == pytest.approx(8 * w["spacing"], rel=1e-5)
        # Interior samples far from the border have full geodesic weight.
        far = w["geodesic"] > w["blend"]
        assert far.sum() > 0.5 * n
        assert np.all(w["geodesic_weight"][far] == 1.0)
        assert set(w["timings"]) == {"graph", "geodesic", "sampling"}


def test_point_border_and_parameters(bunny: rangefuse.ScanSet) -> None:
    ws = rangefuse.compute_weights(bunny, border="points", density="area", blend_world=0.002, threads=1)
    assert all(w["topological_border"] is False for w in ws)
    assert all(w["blend"] == pytest.approx(0.002) for w in ws)
    p = ws[0]["border_probability"]
    assert p.min() >= 0.0 and p.max() <= 1.0


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"k": 0}, "k = 0"),
        ({"blend": -1.0}, "blend = -1"),
        ({"border": "edges"}, "border = 'edges'"),
        ({"density": "bogus"}, "density = 'bogus'"),
        ({"floor": 2.0}, "floor = 2"),
        ({"border_threshold": math.nan}, "border_threshold = NaN"),
    ],
)
def test_bad_parameters_raise_parameter_error(bunny: rangefuse.ScanSet, kwargs: dict, word: str) -> None:
    with pytest.raises(rangefuse.ParameterError) as e:
        rangefuse.compute_weights(bunny, **kwargs)
    assert isinstance(e.value, ValueError)
    assert word in str(e.value)


def _cli() -> Path:
    """The rangefuse command this package installed (the same build as the module)."""
    import sysconfig

    exe = Path(sysconfig.get_path("scripts")) / "rangefuse"
    assert exe.is_file(), exe
    return exe


def test_weights_cli_writes_plys_a_generic_reader_opens(tmp_path: Path) -> None:
    plyfile = pytest.importorskip("plyfile")
    out = tmp_path / "w"
    r = subprocess.run(
        [str(_cli()), "weights", str(DEMO), "-o", str(out), "--color", "weight", "-q"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "geodesic s" in r.stdout and "362,272" in r.stdout
    files = sorted(out.glob("*.ply"))
    assert len(files) == 10
    expected = {"bun000": 40256, "ear_back": 32193}
    for f in files:
        ply = plyfile.PlyData.read(str(f))
        v = ply["vertex"]
        names = [p.name for p in v.properties]
        for prop in PROPERTIES + ["x", "y", "z", "nx", "ny", "nz", "red", "green", "blue"]:
            assert prop in names, (f.name, prop)
        if f.stem in expected:
            assert v.count == expected[f.stem]
        g = np.asarray(v["geodesic"])
        b = np.asarray(v["is_border"])
        assert set(np.unique(b)) <= {0.0, 1.0}
        assert np.all(g[b == 1.0] == 0.0)
        assert np.all(np.isfinite(np.asarray(v["weight"])))
    # No temporary files are left behind.
    assert not list(out.glob(".*"))


def test_weights_cli_bad_parameter_is_one_line(tmp_path: Path) -> None:
    r = subprocess.run(
        [str(_cli()), "weights", str(DEMO), "-o", str(tmp_path / "x"), "--blend", "-3"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1
    assert r.stderr.strip().count("\n") == 0
    assert "blend = -3" in r.stderr
    assert not (tmp_path / "x").exists()


def test_compute_weights_writes_the_plys_of_the_command(bunny: rangefuse.ScanSet, tmp_path: Path) -> None:
    plyfile = pytest.importorskip("plyfile")
    two = rangefuse.load([REPO / "data" / "bunny" / "bun000.ply", REPO / "data" / "bunny" / "bun045.ply"])
    out = tmp_path / "w"
    ws = rangefuse.compute_weights(two, output=out, color="geodesic", misalignment=False)
    files = sorted(out.glob("*.ply"))
    assert [f.stem for f in files] == ["bun000", "bun045"]
    v = plyfile.PlyData.read(str(files[0]))["vertex"]
    assert v.count == len(two[0])
    assert np.array_equal(np.asarray(v["weight"], dtype=np.float32), ws[0]["weight"])
    # The command line writes the same bytes.
    cli = tmp_path / "cli"
    r = subprocess.run([str(_cli()), "weights", *(str(REPO / "data" / "bunny" / f) for f in ["bun000.ply", "bun045.ply"]),
                        "-o", str(cli), "--color", "geodesic", "--no-misalignment", "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (cli / "bun000.ply").read_bytes() == files[0].read_bytes()
    with pytest.raises(rangefuse.ParameterError, match="color has no effect without output"):
        rangefuse.compute_weights(two, color="border")
    with pytest.raises(rangefuse.ParameterError, match="expected 'weight'"):
        rangefuse.compute_weights(two, output=out, color="red")
    with pytest.raises(rangefuse.ParameterError, match="needs misalignment=True"):
        rangefuse.compute_weights(two, output=out, color="misalignment", misalignment=False)


def test_confidence_false_ignores_the_scanners_confidence(tmp_path: Path) -> None:
    # `--no-confidence` is confidence=False (the name of reconstruct's keyword too).
    from conftest import plane, write_ply

    pts = plane(12)
    conf = [0.2 + 0.8 * (i % 12) / 11 for i in range(len(pts))]
    scans = rangefuse.load(write_ply(tmp_path / "p.ply", pts, confidence=conf))
    kw = dict(misalignment=False, border="points")
    used = rangefuse.compute_weights(scans, **kw)[0]["weight"]
    ignored = rangefuse.compute_weights(scans, confidence=False, **kw)[0]["weight"]
    assert not np.allclose(used, ignored)
    # Ignoring it is a confidence of 1 everywhere.
    ones = rangefuse.load(write_ply(tmp_path / "q.ply", pts, confidence=[1.0] * len(pts)))
    assert np.array_equal(ignored, rangefuse.compute_weights(ones, **kw)[0]["weight"])
    assert "use_confidence" not in __import__("inspect").signature(rangefuse.compute_weights).parameters
