#!/usr/bin/env python3
"""Import cycles between the modules of the rangefuse crates.

For every `.rs` file under `crates/*/src` this lists the crate-internal modules it uses
(`use crate::a::b`, `crate::a::b::f` paths, `super::x`, use trees with braces), resolved
to the file that defines the module, and reports:

1. mutual pairs of sibling files (A uses B and B uses A, neither a `mod.rs` declaring
   the other), and larger cycles (strongly connected components) among them;
2. at top-module level of the core crate: low modules (io, scan, spatial, linalg) that
   use a high one (weights, mls, extract, pipeline, register, normals), and mutual
   pairs of top-level modules.

Comments are ignored (doc links are not imports); code in inline `mod tests` blocks is
counted with its file. A `mod.rs` declaring or re-exporting its children is not an edge
(that is what it is for); other uses of a child by its parent are.

Usage: python3 scripts/module_cycles.py [repo root]; prints nothing under a heading
when there is nothing to report.
"""

import os
import re
import sys
from collections import defaultdict

LOW = ["io", "scan", "spatial", "linalg"]
HIGH = ["weights", "mls", "extract", "pipeline", "register", "normals"]


def module_of(src, path):
    rel = os.path.relpath(path, src)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib", "main"):
        rel = rel[:-1]
    return tuple(rel)


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def expand_tree(tree):
    """`a::{b, c::{d, e}}` -> ["a::b", "a::c::d", "a::c::e"]."""
    tree = tree.strip()
    m = re.match(r"^(.*?)\{(.*)\}$", tree, re.S)
    if not m:
        return [tree]
    prefix, body = m.group(1), m.group(2)
    parts, depth, cur = [], 0, ""
    for c in body:
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
        if c == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += c
    parts.append(cur)
    out = []
    for p in parts:
        if p.strip():
            out += expand_tree(prefix + p.strip())
    return out


def resolve(path, here, in_test, modules):
    """A `::` path used in file module `here` -> the file module it names, or None."""
    segs = [s.strip() for s in path.split("::")]
    segs = [re.sub(r"\s+as\s+\w+$", "", s) for s in segs]
    if segs[0] == "crate":
        base, rest = (), segs[1:]
    elif segs[0] in ("super", "self"):
        base = here
        rest = segs
        # Inside an inline `mod tests`, the first `super` is the file itself.
        if in_test and rest and rest[0] == "super":
            rest = ["self"] + rest[1:]
        while rest and rest[0] in ("super", "self"):
            if rest[0] == "super":
                base = base[:-1]
            rest = rest[1:]
    else:
        return None
    best = base if base in modules else None
    cur = base
    for s in rest:
        cur = cur + (s,)
        if cur in modules:
            best = cur
        else:
            break
    return best


def uses_of(text, here, modules):
    code = strip_comments(text)
    test_at = re.search(r"#\[cfg\(test\)\]\s*mod\s+\w+\s*\{", code)
    test_start = test_at.start() if test_at else len(code)
    found = set()
    for m in re.finditer(r"(?:^|[^\w:])((?:pub(?:\([^)]*\))?\s+)?use\s+([^;]+);)", code):
        in_test = m.start() >= test_start
        reexport = m.group(1).lstrip().startswith("pub")
        for p in expand_tree(m.group(2)):
            first = p.split("::")[0].strip()
            if first in ("crate", "super", "self"):
                t = resolve(p, here, in_test, modules)
            elif here + (first,) in modules:
                # `pub use child::X;` from a mod.rs (or lib.rs).
                t = here + (first,)
            else:
                t = None
            if t is None or t == here:
                continue
            if reexport and t[: len(here)] == here and len(t) > len(here):
                continue  # a parent re-exporting its child
            found.add(t)
    for m in re.finditer(r"(?<![\w:])((?:crate|super)(?:::\w+)+)", code):
        line_start = code.rfind("\n", 0, m.start()) + 1
        if re.match(r"\s*(pub(\([^)]*\))?\s+)?use\b", code[line_start:]):
            continue
        t = resolve(m.group(1), here, m.start() >= test_start, modules)
        if t is not None and t != here:
            found.add(t)
    return found


def sccs(graph):
    index, low, stack, on, out = {}, {}, [], set(), []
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
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in list(graph):
        if v not in index:
            visit(v)
    return out


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    crates_dir = os.path.join(root, "crates")
    any_found = False
    for crate in sorted(os.listdir(crates_dir)):
        src = os.path.join(crates_dir, crate, "src")
        if not os.path.isdir(src):
            continue
        files = {}
        for d, _, names in os.walk(src):
            for n in names:
                if n.endswith(".rs"):
                    p = os.path.join(d, n)
                    if n == "main.rs" and os.path.exists(os.path.join(src, "lib.rs")):
                        continue  # the binary root is its own crate
                    files[module_of(src, p)] = p
        modules = set(files)
        graph = defaultdict(set)
        for mod, p in files.items():
            graph[mod] |= uses_of(open(p, encoding="utf-8").read(), mod, modules)
        name = lambda m: "::".join(m) or "(crate root)"
        print(f"== {crate}: {len(files)} files")
        pairs = sorted(
            (a, b)
            for a in graph
            for b in graph[a]
            if a < b and a in graph.get(b, ()) and a[:-1] == b[:-1]
        )
        print("sibling files using each other:")
        for a, b in pairs:
            print(f"  {name(a)} <-> {name(b)}")
            any_found = True
        parent = sorted(
            (a, b)
            for a in graph
            for b in graph[a]
            if a in graph.get(b, ()) and b[:-1] == a
        )
        print("parent module and child using each other:")
        for a, b in parent:
            print(f"  {name(a)} <-> {name(b)}")
        print("file-level cycles (strongly connected components):")
        for comp in sccs(graph):
            print("  " + ", ".join(name(m) for m in comp))
        top = defaultdict(set)
        for a, bs in graph.items():
            for b in bs:
                if a and b and a[0] != b[0]:
                    top[a[0]].add(b[0])
        print("top-level modules using each other:")
        for a in sorted(top):
            for b in sorted(top[a]):
                if a < b and a in top.get(b, ()):
                    print(f"  {a} <-> {b}")
        if crate == "rangefuse":
            print("low modules (io, scan, spatial, linalg) using high ones:")
            for a, bs in sorted(graph.items()):
                if a and a[0] in LOW:
                    for b in sorted(bs):
                        if b and b[0] in HIGH:
                            print(f"  {name(a)} -> {name(b)}")
        print("top-level cycles (strongly connected components):")
        for comp in sccs(top):
            print("  " + ", ".join(comp))
    return 0


if __name__ == "__main__":
    sys.exit(main())
