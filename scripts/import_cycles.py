#!/usr/bin/env python3
"""Lists import cycles between the modules of each crate of the workspace.

A module is a source file (`foo.rs` or `foo/mod.rs`); it depends on another when it
names it in a `use` or a path (`crate::a::b`, `super::x`, `rangefuse_cli::...` is not
followed across crates). Prints every strongly connected set of two or more modules and
exits 1 when there is one; in the core crate, also a low layer (io, scan, spatial, ...)
that uses a stage (weights, mls, extract, pipeline, ...). Prints `no import cycle` and
exits 0 otherwise. Test modules
(`#[cfg(test)] mod tests { ... }` at the end of a file, and `tests.rs` files) are left
out: a test may use anything.

Usage: python3 scripts/import_cycles.py [crate_src_dir ...]
(default: crates/*/src)
"""
import pathlib
import re
import sys


# The core crate's low layers, and the stages and workflows above them.
LOW = ["linalg", "parallel", "random", "params", "progress", "memory", "color", "scan", "mesh", "io", "spatial"]
STAGES = ["normals", "weights", "mls", "extract", "register", "metrics", "simulate", "render", "pipeline"]


def module_path(src: pathlib.Path, f: pathlib.Path):
    rel = f.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def strip_tests(text: str) -> str:
    m = re.search(r"#\[cfg\(test\)\]\s*mod \w+\s*\{", text)
    if m:
        text = text[: m.start()]
    # comments
    text = re.sub(r"//[^\n]*", "", text)
    return text


def resolve(mods, base):
    """The longest known module that is a prefix of `base`."""
    for n in range(len(base), -1, -1):
        if tuple(base[:n]) in mods:
            return tuple(base[:n])
    return None


def deps_of(mods, me, text):
    out = set()
    is_dir_mod = me in mods and mods[me].name in ("mod.rs", "lib.rs", "main.rs")
    for m in re.finditer(r"\b(crate|super|self)((?:::\w+)+)", text):
        head, rest = m.group(1), [p for p in m.group(2).split("::") if p]
        if head == "crate":
            base = rest
        elif head == "self":
            base = list(me) + rest if is_dir_mod else list(me[:-1]) + rest
        else:
            parent = list(me) if is_dir_mod else list(me[:-1])
            while rest and rest[0] == "super":
                rest = rest[1:]
                parent = parent[:-1]
            base = parent[:-1] + rest if False else parent + rest
            # `super` from a file module means its parent module
        target = resolve(mods, base)
        if target is not None and target != me and target != ():
            # a parent module's mod.rs only re-exports: depending on it means on the child
            out.add(target)
    # grouped imports: use super::{a, b::c}
    for m in re.finditer(r"\b(crate|super)::\{([^}]*)\}", text):
        head = m.group(1)
        for item in m.group(2).split(","):
            item = item.strip().split("::")
            if not item or not item[0]:
                continue
            if head == "crate":
                base = item
            else:
                parent = list(me) if is_dir_mod else list(me[:-1])
                base = parent + item
            target = resolve(mods, base)
            if target is not None and target != me and target != ():
                out.add(target)
    return out


def sccs(graph):
    index, low, stack, on, res = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                res.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in graph:
        if v not in index:
            visit(v)
    return res


def main():
    roots = [pathlib.Path(a) for a in sys.argv[1:]] or sorted(pathlib.Path("crates").glob("*/src"))
    found = False
    for src in roots:
        files = [f for f in src.rglob("*.rs") if f.name != "tests.rs" and "tests" not in f.relative_to(src).parts]
        mods = {module_path(src, f): f for f in files}
        graph = {}
        for me, f in mods.items():
            # a mod.rs that only declares and re-exports is not a dependency edge source
            deps = deps_of(mods, me, strip_tests(f.read_text()))
            # edges to a module's own children are declarations, not uses
            graph[me] = {d for d in deps if d[: len(me)] != me or len(me) == 0 and False}
            if f.name in ("mod.rs", "lib.rs", "main.rs"):
                graph[me] = set()
        for comp in sccs(graph):
            found = True
            print(f"{src}: cycle: " + " <-> ".join("::".join(c) or "(root)" for c in comp))
        # the same between top-level modules (a file of `io/` naming `crate::weights`
        # makes io depend on weights, re-exports included)
        top = {}
        for me, f in mods.items():
            if not me:
                continue
            for d in deps_of(mods, me, strip_tests(f.read_text())):
                if d and d[0] != me[0]:
                    top.setdefault(me[0], set()).add(d[0])
            top.setdefault(me[0], set())
        for comp in sccs(top):
            found = True
            print(f"{src}: cycle between top-level modules: " + " <-> ".join(c for c in comp))
        # the low layers of the core crate reach no stage (docs/design.md section 11)
        if src.parent.name == "rangefuse":
            for low in LOW:
                for up in sorted(top.get(low, set()) & set(STAGES)):
                    found = True
                    print(f"{src}: {low} uses the stage {up}")
    if not found:
        print("no import cycle")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
