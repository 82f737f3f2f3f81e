"""Every option of a command Python mirrors is a parameter of its Python function,
under the same name.

The command line's options come from its own clap definition
(``_rangefuse._cli_options``, which walks ``rangefuse_cli``'s ``Command``), the
functions' parameters from ``inspect.signature``; both lists are read when the test
runs, so an option added to either side is held to the other at once. Spelling:
``--memory-limit`` is ``memory_limit``, and a switch ``--no-x`` is ``x=False``.
"""

from __future__ import annotations

import inspect
from typing import Any, Callable

import pytest

import rangefuse
import rangefuse._rangefuse as native
import rangefuse.distributed

#: The Python function of each command.
MIRRORS: dict[str, Callable[..., Any]] = {
    "reconstruct": rangefuse.reconstruct,
    "plan": rangefuse.plan_tiles,
    "tile": rangefuse.run_tile,
    "merge": rangefuse.merge_tiles,
    "weights": rangefuse.compute_weights,
    "align": rangefuse.align,
    "perturb": rangefuse.perturb,
    "simulate": rangefuse.simulate,
    "compare": rangefuse.compare,
    "render": rangefuse.render,
    "info": rangefuse.info,
}

#: Options of every command without a parameter of that name.
GLOBAL_EXCEPTIONS = {
    # Silences the progress bars and warnings of the process; in Python, progress is
    # off unless `progress=` asks for it, and warnings go through the warnings module.
    "quiet",
}

#: Options of one command that Python has under the same name in another function:
#: the tiled (larger than memory) path of `reconstruct --memory-limit` is
#: `rangefuse.distributed.reconstruct` (plan, tiles and merge as tasks).
ELSEWHERE: dict[str, dict[str, Callable[..., Any]]] = {
    "reconstruct": {
        "memory_limit": rangefuse.distributed.reconstruct,
        "tile_bricks": rangefuse.distributed.reconstruct,
        "work_dir": rangefuse.distributed.reconstruct,
    },
}

#: Options of one command without a parameter of that name, each with its reason.
EXCEPTIONS: dict[str, dict[str, str]] = {
    "align": {
        "output": "the return value, a ScanSet (ScanSet.save_alignment writes .aln/.conf)",
        "json": "the report is returned as a dict (return_report=True)",
    },
    "perturb": {
        "output": "the return value, a ScanSet (ScanSet.save_alignment writes .aln/.conf)",
        # Composing a small motion per range map: nothing worth a thread pool.
        "threads": "a transform per range map, no parallel work",
    },
    "compare": {
        "json": "the return value is the report as a dict",
    },
}


def python_name(option: dict[str, Any]) -> str:
    """The Python parameter an option maps to."""
    name = str(option["name"]).replace("-", "_")
    if option["flag"] and name.startswith("no_"):
        return name[3:]
    return name


def parameters(f: Callable[..., Any]) -> dict[str, inspect.Parameter]:
    return dict(inspect.signature(f).parameters)


def keyword_options(f: Callable[..., Any]) -> set[str]:
    """The reconstruction options ``f`` takes through ``**options`` (handed to the
    library's options builder by name): every one the builder knows."""
    takes = any(p.kind == p.VAR_KEYWORD for p in parameters(f).values())
    return set(native._option_names()) if takes else set()


@pytest.mark.parametrize("command", sorted(MIRRORS))
def test_every_cli_option_is_a_python_parameter(command: str) -> None:
    f = MIRRORS[command]
    params = parameters(f)
    options = native._cli_options(command)
    assert options, command
    exceptions = EXCEPTIONS.get(command, {})
    elsewhere = ELSEWHERE.get(command, {})
    # Options the scan set took when it was loaded are `load`'s parameters.
    takes_scans = next(iter(params)) == "scanset"
    load_params = parameters(rangefuse.load) if takes_scans else {}
    leading = [p.name for p in params.values()
               if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    positionals = [o for o in options if o["positional"]]
    missing = []
    for k, o in enumerate(positionals):
        name = python_name(o)
        # The command's scan and alignment files are the ScanSet `load` reads them into.
        want = "scanset" if name == "inputs" and takes_scans else name
        if k >= len(leading) or leading[k] != want:
            missing.append(f"positional {name} (Python's positional parameters: {leading})")
    names = {python_name(o): o for o in options if not o["positional"]}
    keywords = keyword_options(f)
    for name, o in names.items():
        if name in GLOBAL_EXCEPTIONS or name in exceptions:
            continue
        if name in elsewhere:
            other = elsewhere[name]
            if name not in parameters(other) and name not in keyword_options(other):
                missing.append(f"--{o['name']} (as {name}= of {elsewhere[name].__qualname__})")
            continue
        if name not in params and name not in load_params and name not in keywords:
            missing.append(f"--{o['name']} (as {name}=)")
    assert not missing, f"rangefuse {command} options missing from {f.__name__}: {missing}"
    # An exception that Python now has, or that the command no longer has, is stale.
    stale = [n for n in [*exceptions, *elsewhere] if n in params or n not in names]
    assert not stale, f"{command}: exceptions to remove: {stale}"


@pytest.mark.parametrize("command", sorted(MIRRORS))
def test_switches_are_booleans_with_the_same_default(command: str) -> None:
    params = parameters(MIRRORS[command])
    options = native._cli_options(command)
    names = [python_name(o) for o in options]
    for o in options:
        name = python_name(o)
        if not o["flag"] or name not in params or names.count(name) > 1:
            # Not a switch, not mirrored, or a --x / --no-x pair (either default).
            continue
        default = params[name].default
        # --x is off unless given (x=False); --no-x means the default is on (x=True).
        # None is "the library's default" (reconstruct's weight options).
        expected = str(o["name"]).startswith("no-")
        assert default in (expected, None), (command, o["name"], default)


def test_the_option_list_comes_from_clap() -> None:
    render = {o["name"]: o for o in native._cli_options("render")}
    assert render["output"]["short"] == "o" and not render["output"]["flag"]
    assert render["input"]["positional"]
    assert render["no-legend"]["flag"] and render["points"]["flag"]
    assert render["threads"]["global"] and render["quiet"]["global"]
    assert not render["views"]["global"]
    # Flattened groups are walked too (reconstruct's weight and registration options).
    rec = {o["name"] for o in native._cli_options("reconstruct")}
    assert {"no-confidence", "align-rounds", "trim", "report"} <= rec
    with pytest.raises(ValueError, match="no command 'nope'"):
        native._cli_options("nope")


def test_the_tiled_path_takes_every_option_reconstruct_takes() -> None:
    # The options builder's names are all keywords of the in-core reconstruct, and the
    # tiled functions hand them on to the builder by name (an option added to the
    # library reaches them with no change in Python).
    names = native._option_names()
    assert set(names) <= set(parameters(rangefuse.reconstruct))
    for f in (rangefuse.plan_tiles, rangefuse.distributed.reconstruct):
        assert keyword_options(f) == set(names), f
    assert "voxel" in names and "color" in names
