"""rangefuse.reconstruct's outputs, as the command's flags: output/ascii, the HTML
report (with a reference), the poses the merge used, and the registration's options."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rangefuse
from rangefuse._rangefuse import _run_cli
from spheres import uv_sphere

# Coarse and quick.
FAST: dict[str, Any] = {"resolution": 32}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "scan"
    rangefuse.simulate(uv_sphere(40, 80, bump=0.1), out, views=6, width=160, height=120, rotation=0.4,
                       translation=0.01, noise=5e-4, seed=4)
    return out


@pytest.fixture(scope="module")
def scans(campaign: Path) -> rangefuse.ScanSet:
    return rangefuse.load(campaign / "scans.conf")


def sections(html: str) -> list[str]:
    return re.findall(r"<h[23]>(.*?)</h[23]>", html)


def test_output_writes_the_mesh_of_the_command(campaign: Path, scans: rangefuse.ScanSet, tmp_path: Path) -> None:
    out = tmp_path / "m.ply"
    mesh = rangefuse.reconstruct(scans, align="off", output=out, **FAST)
    cli = tmp_path / "cli.ply"
    assert _run_cli(["rangefuse", "-q", "reconstruct", str(campaign / "scans.conf"), "-o", str(cli),
                     "--align", "off", "--resolution", "32"]) == 0
    assert out.read_bytes() == cli.read_bytes()
    assert rangefuse.compare(out, mesh, samples=5000)["hausdorff"] < 1e-9
    text = tmp_path / "a.ply"
    rangefuse.reconstruct(scans, align="off", output=text, ascii=True, **FAST)
    assert text.read_bytes().startswith(b"ply\nformat ascii")
    with pytest.raises(rangefuse.ParameterError, match="ascii needs output"):
        rangefuse.reconstruct(scans, ascii=True)
    with pytest.raises(rangefuse.UnsupportedOutputError):
        rangefuse.reconstruct(scans, output=tmp_path / "m.xyz")
    with pytest.raises(rangefuse.ParameterError, match="ascii"):
        rangefuse.reconstruct(scans, output=tmp_path / "m.obj", ascii=True)
    # Refused before the work: nothing was written.
    assert not (tmp_path / "m.obj").exists()


def test_report_is_the_commands_report(campaign: Path, scans: rangefuse.ScanSet, tmp_path: Path) -> None:
    page = tmp_path / "r.html"
    mesh, rep = rangefuse.reconstruct(scans, report=page, output=tmp_path / "m.ply", return_report=True, **FAST)
    cli = tmp_path / "cli.html"
    assert _run_cli(["rangefuse", "-q", "reconstruct", str(campaign / "scans.conf"), "-o", str(tmp_path / "c.ply"),
                     "--resolution", "32", "--report", str(cli)]) == 0
    ours, theirs = page.read_text(), cli.read_text()
    # The same sections and pictures; timings differ, and the header names the files.
    assert sections(ours) == sections(theirs) and sections(ours)
    assert ours.count("<img") == theirs.count("<img") > 4
    result = lambda h: re.search(r"<h2>Result</h2><p>(.*?)</p>", h).group(1)  # noqa: E731
    assert result(ours) == result(theirs)
    assert str(tmp_path / "m.ply") in ours and "scan_000.ply" in ours
    # return_report is unchanged by it, and the registration section says what it did.
    assert rep["registration"]["mode"] == "auto" and rep["registration"]["check"]["needed"]
    assert "Registration" in " ".join(sections(ours))
    # Without output the header says the mesh was returned.
    rangefuse.reconstruct(scans, align="off", report=tmp_path / "n.html", **FAST)
    assert "returned to Python" in (tmp_path / "n.html").read_text()


def test_reference_adds_the_comparison(campaign: Path, scans: rangefuse.ScanSet, tmp_path: Path) -> None:
    plain, compared = tmp_path / "plain.html", tmp_path / "compared.html"
    rangefuse.reconstruct(scans, align="off", report=plain, **FAST)
    rangefuse.reconstruct(scans, align="off", report=compared, reference=campaign / "truth.ply", **FAST)
    extra = [s for s in sections(compared.read_text()) if s not in sections(plain.read_text())]
    assert extra and any("truth.ply" in s or "ompar" in s for s in extra), extra
    # A Mesh or arrays work as the reference too.
    v, f = uv_sphere(40, 80, bump=0.1)
    rangefuse.reconstruct(scans, align="off", report=tmp_path / "arrays.html", reference=(v, f), **FAST)
    assert sections((tmp_path / "arrays.html").read_text()) == sections(compared.read_text())
    with pytest.raises(rangefuse.ParameterError, match="reference needs report"):
        rangefuse.reconstruct(scans, reference=campaign / "truth.ply")
    with pytest.raises(rangefuse.ScanNotFoundError):
        rangefuse.reconstruct(scans, report=tmp_path / "x.html", reference=tmp_path / "none.ply")
    assert not (tmp_path / "x.html").exists()


def test_aligned_poses_are_the_poses_the_merge_used(scans: rangefuse.ScanSet, tmp_path: Path) -> None:
    poses = tmp_path / "used.aln"
    mesh = rangefuse.reconstruct(scans, align="on", aligned_poses=poses, **FAST)
    assert poses.is_file() and poses.with_suffix(".conf").is_file()
    used = rangefuse.load(poses.with_suffix(".conf"))
    assert not np.allclose(used[1].transform, scans[1].transform, atol=1e-9)
    again = rangefuse.reconstruct(used, align="off", **FAST)
    assert rangefuse.compare(again, mesh, samples=5000)["hausdorff"] < 1e-6
    with pytest.raises(rangefuse.ParameterError, match="aligned_poses needs"):
        rangefuse.reconstruct(scans, align="off", aligned_poses=poses)


# One value away from the default for each registration option of `reconstruct`.
REGISTRATION = {
    "align_rounds": 1,
    "align_samples": 800,
    "max_motion": 0.05,
    "align_max_distance": 2.0,
    "min_overlap": 0.3,
    "align_min_weight": 0.9,
    "fixed": 1,
    "align_seed": 7,
}


@pytest.fixture(scope="module")
def default_refinement(scans: rangefuse.ScanSet) -> dict[str, Any]:
    return rangefuse.reconstruct(scans, align="on", return_report=True, **FAST)[1]["registration"]["refined"]


@pytest.mark.parametrize("option", sorted(REGISTRATION))
def test_each_registration_option_takes_effect(option: str, scans: rangefuse.ScanSet,
                                               default_refinement: dict[str, Any]) -> None:
    value = REGISTRATION[option]
    refined = rangefuse.reconstruct(scans, align="on", return_report=True, **FAST, **{option: value})[1]
    refined = refined["registration"]["refined"]
    assert refined != default_refinement, option
    # The refinement `rangefuse.align` makes with the same option.
    _, alone = rangefuse.align(scans, return_report=True, **{option: value})
    assert alone["residual_after"] == refined["residual_after"], option


def test_registration_options_need_the_registration(scans: rangefuse.ScanSet) -> None:
    with pytest.raises(rangefuse.ParameterError, match="align_rounds.*align='off'"):
        rangefuse.reconstruct(scans, align="off", align_rounds=2)
