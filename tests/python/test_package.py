"""The package layout: private compiled module, re-exports, version, stubs."""

from __future__ import annotations

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

import rangefuse
import rangefuse._rangefuse as native

PKG = Path(rangefuse.__file__).parent


def test_compiled_module_is_private_and_re_exported():
    assert native.__name__ == "rangefuse._rangefuse"
    assert rangefuse.load is native.load
    for name in rangefuse.__all__:
        assert getattr(rangefuse, name) is getattr(native, name), name


def test_version():
    assert isinstance(rangefuse.__version__, str)
    assert rangefuse.__version__.count(".") >= 2
    from importlib.metadata import version

    assert version("rangefuse") == rangefuse.__version__


def test_classes_live_in_rangefuse():
    for cls in (rangefuse.ScanSet, rangefuse.RangeMap, rangefuse.RangefuseError,
                rangefuse.FormatError, rangefuse.RangefuseWarning):
        assert cls.__module__ == "rangefuse", cls
        assert cls.__doc__


def test_classes_cannot_be_built_from_python():
    with pytest.raises(TypeError):
        rangefuse.ScanSet()
    with pytest.raises(TypeError):
        rangefuse.RangeMap()


def _stub_names() -> set[str]:
    tree = ast.parse((PKG / "_rangefuse.pyi").read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


def test_stubs_cover_every_public_name_and_are_typed():
    assert (PKG / "py.typed").is_file()
    assert set(rangefuse.__all__) <= _stub_names()
    public = {n for n in dir(native) if not n.startswith("_")} | {"__version__"}
    # The console script's entry point (`_run_cli`) is private.
    assert public == set(rangefuse.__all__) == {n for n in native.__all__ if n.startswith("__") or not n.startswith("_")}


@pytest.mark.skipif(importlib.util.find_spec("mypy") is None, reason="mypy not installed")
def test_stubs_match_the_compiled_module():
    r = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "rangefuse._rangefuse"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.skipif(importlib.util.find_spec("mypy") is None, reason="mypy not installed")
def test_stubs_type_check_for_older_pythons():
    # The package supports Python 3.9 (pyproject's requires-python); the stubs use only
    # what `typing` had then (no `NotRequired`, which is 3.11). The test venv pins mypy
    # below 2 (scripts/test.sh), which still checks for 3.9; mypy 2 checks for 3.10 at
    # the oldest, which has the same `typing` names as 3.9 for what the stubs use.
    # The repository's copy: mypy refuses to check a file inside site-packages.
    import mypy.version

    oldest = "3.9" if int(mypy.version.__version__.split(".")[0]) < 2 else "3.10"
    stub = Path(__file__).resolve().parents[2] / "python" / "rangefuse" / "_rangefuse.pyi"
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--python-version", oldest, "--follow-imports=silent",
         "--ignore-missing-imports", str(stub)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "NotRequired[" not in stub.read_text()


def test_pip_install_gives_the_rangefuse_command(tmp_path: Path) -> None:
    import sysconfig

    exe = Path(sysconfig.get_path("scripts")) / "rangefuse"
    assert exe.is_file(), exe
    repo = Path(__file__).resolve().parents[2]
    bunny = repo / "data" / "bunny"
    env = {"PATH": str(exe.parent), "HOME": str(tmp_path)}
    out = tmp_path / "m.ply"
    r = subprocess.run(
        [str(exe), "reconstruct", str(bunny / "bun000.ply"), str(bunny / "bun045.ply"), "-o", str(out),
         "--voxel", "0.002", "--align", "off", "-q"],
        capture_output=True, text=True, env=env,
    )
    assert r.returncode == 0, r.stderr
    mesh = rangefuse.reconstruct(rangefuse.load([bunny / "bun000.ply", bunny / "bun045.ply"]), voxel=0.002, align="off")
    # The same mesh (float rounding of the distances only).
    assert out.stat().st_size > 0 and rangefuse.compare(out, mesh)["chamfer"] < 1e-12
    r = subprocess.run([str(exe), "reconstruct", str(tmp_path / "none.ply"), "-o", str(tmp_path / "x.ply")],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "none.ply" in r.stderr and not (tmp_path / "x.ply").exists()
    r = subprocess.run([str(exe), "--version"], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and rangefuse.__version__ in r.stdout, r.stdout + r.stderr
