#!/usr/bin/env python3
"""Finds import cycles between the source files of a Rust crate.

An edge A -> B means file A names an item of file B through a `crate::` or `super::` path
(a `use` or a qualified name; a 2018-style `use child::x` from a parent counts too), with
re-exports (`pub use`) followed to the file that defines the item. Unit-test modules are left out. A module's own `mod` declarations and re-exports of its children are not edges: they
are the module tree, not a dependency. Prints every cycle (strongly connected component of more
than one file) and exits 1 if there is any.

    python3 tools/import_cycles.py [SRC_DIR]
"""
import os
import re
import sys

SRC = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "src")
SRC = os.path.normpath(SRC)


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    # String literals can hold `crate::` in messages; drop their contents.
    return re.sub(r'"(?:\\.|[^"\\])*"', '""', text)


def module_files():
    """Module path (tuple) -> file, for the library tree under SRC."""
    mods = {}
    for root, _, files in os.walk(SRC):
        for f in files:
            if not f.endswith(".rs"):
                continue
            path = os.path.join(root, f)
            rel = os.path.relpath(path, SRC)[:-3].split(os.sep)
            if rel[0] == "bin":
                continue
            if rel[-1] in ("mod", "lib", "main"):
                rel = rel[:-1]
            mods[tuple(rel)] = path
    return mods


def expand_use(body):
    """Expands `a::{b, c::{d, e}}` into paths (lists of segments)."""
    body = body.strip()
    m = re.match(r"^(.*?)\{(.*)\}$", body, flags=re.S)
    if not m:
        return [[s.strip() for s in re.split(r"::", re.sub(r"\s+as\s+\w+$", "", body)) if s.strip()]]
    prefix = [s for s in m.group(1).split("::") if s.strip()]
    inner, depth, cur, parts = m.group(2), 0, "", []
    for ch in inner:
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += ch == "{"
        depth -= ch == "}"
        cur += ch
    parts.append(cur)
    out = []
    for p in parts:
        if p.strip():
            for q in expand_use(p):
                out.append([s.strip() for s in prefix] + q)
    return out


def paths_in(text):
    """Every (is_reexport, path) that the file names, as segment lists."""
    found = []
    for m in re.finditer(r"\b(pub(?:\([^)]*\))?\s+)?use\s+([^;]+);", text):
        for p in expand_use(m.group(2)):
            found.append((bool(m.group(1)), p))
    no_use = re.sub(r"\buse\s+[^;]+;", "", text)
    for m in re.finditer(r"\b((?:crate|super)(?:::\w+)+)", no_use):
        found.append((False, m.group(1).split("::")))
    return found


def absolute(module, path):
    """The path from the crate root, or None for external crates and std."""
    if path[0] == "crate":
        return path[1:]
    if path[0] == "super":
        base = list(module)
        while path and path[0] == "super":
            base = base[:-1]
            path = path[1:]
        return base + path
    if path[0] == "self":
        return list(module) + path[1:]
    return None


def main():
    mods = module_files()
    # Unit-test modules (`#[cfg(test)] mod tests`, last in a file here) are left out: their
    # `super::*` is the file itself, and tests are not part of the library's layering.
    texts = {
        m: strip_comments(re.split(r"#\[cfg\(test\)\]\s*mod tests", open(f).read())[0])
        for m, f in mods.items()
    }
    # Re-exports: (module, name) -> absolute path it stands for.
    reexports = {}
    for m, text in texts.items():
        for is_pub, p in paths_in(text):
            if not is_pub:
                continue
            if p[0] not in ("crate", "super", "self"):
                p = ["self"] + p  # `pub use child::X` is relative to the module
            a = absolute(m, p)
            if a and a[-1] != "*":
                reexports[(m, a[-1])] = a

    def owner(a, seen=0):
        """The file that defines the item at absolute path `a`."""
        for k in range(len(a), -1, -1):
            mod = tuple(a[:k])
            if mod in mods:
                rest = a[k:]
                if rest and (mod, rest[0]) in reexports and seen < 20:
                    target = reexports[(mod, rest[0])] + rest[1:]
                    if tuple(target[:k]) != mod or len(target) > len(a):
                        return owner(target, seen + 1)
                return mod
        return None

    edges = {m: set() for m in mods}
    for m, text in texts.items():
        children = {c for c in mods if len(c) == len(m) + 1 and c[: len(m)] == m}
        for is_pub, p in paths_in(text):
            if p[0] not in ("crate", "super", "self"):
                # A 2018-style path from a child module (`use verlet::drift`).
                if m + (p[0],) not in mods:
                    continue
                p = ["self"] + p
            a = absolute(m, p)
            if not a:
                continue
            o = owner(a)
            if o is None or o == m:
                continue
            if is_pub and o in children:
                continue  # a module re-exporting its child's items: the tree, not a use
            edges[m].add(o)

    # Tarjan's strongly connected components.
    index, low, stack, on, sccs, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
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
                sccs.append(comp)

    sys.setrecursionlimit(10000)
    for v in sorted(mods):
        if v not in index:
            visit(v)
    name = lambda m: os.path.relpath(mods[m], SRC)
    for comp in sccs:
        files = sorted(comp)
        print("cycle: " + ", ".join(name(f) for f in files))
        for f in files:
            back = sorted(name(g) for g in edges[f] if g in comp)
            print(f"  {name(f)} -> {', '.join(back)}")
    if sccs:
        sys.exit(1)
    print(f"no import cycles among {len(mods)} files")


main()
