"""The module graph of a Rust crate from its `use` lines and inline paths, and its cycles.

Each file of `src/` is a module (`lib.rs` the root, `a/mod.rs` or `a.rs` the module `a`). An edge
`A -> B` means that code of A names an item of B: `use crate::..`, `use super::..`, `use self::..`,
a `use` of a child module by its bare name, or an inline path `crate::b::f(..)` /
`super::b::f(..)`. A name that B only re-exports (`pub use c::X`) is followed to the module that
defines it, so a facade (`lib.rs` re-exporting its children) is no cycle by itself. Test modules
(`tests.rs` files and inline `#[cfg(test)] mod tests { .. }` blocks) are left out: they sit below
the code they test. Declaring a child module (`mod b;`) is no edge.

    python tests/architecture/module_graph.py            # every crate of the workspace
    python tests/architecture/module_graph.py mpc harness  # these crates
prints each crate's modules, edges and cycles, and exits 1 if it found any cycle.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

ITEM = re.compile(
    r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:unsafe\s+)?(?:async\s+)?(?:const\s+fn|fn|struct|enum|trait|type|const|static|mod|union|macro_rules!)\s+([A-Za-z_][A-Za-z0-9_]*)",
    re.M,
)
MACRO_EXPORT = re.compile(r"macro_rules!\s*([A-Za-z_][A-Za-z0-9_]*)")
USE = re.compile(r"\b(?:pub(?:\([^)]*\))?\s+)?use\s+([^;]+);", re.S)
INLINE = re.compile(r"\b((?:crate|super|self)(?:::[A-Za-z_][A-Za-z0-9_]*)+)")


def strip_comments(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r'"(?:\\.|[^"\\])*"', '""', text)
    return re.sub(r"//[^\n]*", "", text)


def strip_test_blocks(text: str) -> str:
    """Removes `#[cfg(test)] mod NAME { ... }` blocks (balanced braces)."""
    out, i = [], 0
    pattern = re.compile(r"#\[cfg\(test\)\]\s*(?:pub\s+)?mod\s+\w+\s*\{")
    while True:
        m = pattern.search(text, i)
        if not m:
            out.append(text[i:])
            return "".join(out)
        out.append(text[i : m.start()])
        depth, j = 1, m.end()
        while depth and j < len(text):
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        i = j


def module_of(src: Path, f: Path) -> tuple[str, ...]:
    rel = f.relative_to(src).with_suffix("")
    parts = rel.parts
    if parts[-1] in ("lib", "main", "mod"):
        parts = parts[:-1]
    return tuple(parts)


def expand(tree: str) -> list[list[str]]:
    """`a::{b, c::{d, e as f}, g::*}` -> [[a, b], [a, c, d], [a, c, e], [a, g, *]]."""
    # `x as y` keeps its path `x`; the rename is marked before the blanks go, so that an `as`
    # inside a name (`testcase`) is not taken for one.
    tree = re.sub(r"\s+as\s+[A-Za-z_][A-Za-z0-9_]*", "", tree)
    tree = re.sub(r"\s+", "", tree)

    def parse(s: str, prefix: list[str]) -> list[list[str]]:
        if "{" not in s:
            return [prefix + [p for p in s.split("::") if p]]
        head, rest = s.split("{", 1)
        body = rest[: rest.rfind("}")]
        prefix = prefix + [p for p in head.split("::") if p]
        items, depth, cur = [], 0, ""
        for ch in body:
            if ch == "," and depth == 0:
                items.append(cur)
                cur = ""
                continue
            depth += {"{": 1, "}": -1}.get(ch, 0)
            cur += ch
        items.append(cur)
        out = []
        for it in items:
            if it:
                out.extend(parse(it, prefix) if it != "self" else [prefix])
        return out

    return parse(tree, [])


class Crate:
    def __init__(self, root: Path):
        self.src = root / "src"
        self.files: dict[tuple[str, ...], Path] = {}
        self.text: dict[tuple[str, ...], str] = {}
        for f in sorted(self.src.rglob("*.rs")):
            if f.name == "tests.rs" or "tests" in f.relative_to(self.src).parts[:-1]:
                continue
            if f.parent == self.src and f.name == "main.rs" and (self.src / "lib.rs").exists():
                key = ("<bin>",)
            elif f.parent != self.src and f.name == "main.rs":
                continue
            else:
                key = module_of(self.src, f)
            self.files[key] = f
            self.text[key] = strip_test_blocks(strip_comments(f.read_text()))
        self.items = {m: set(ITEM.findall(t)) for m, t in self.text.items()}
        self.reexports: dict[tuple[str, ...], dict[str, list[str]]] = {}
        for m, t in self.text.items():
            r = {}
            for u in USE.finditer(t):
                if not u.group(0).lstrip().startswith("pub"):
                    continue
                for path in expand(u.group(1)):
                    if path and path[-1] != "*":
                        r[path[-1]] = path
            self.reexports[m] = r

    def is_module(self, m: tuple[str, ...]) -> bool:
        return m in self.files

    def resolve(self, here: tuple[str, ...], path: list[str], depth: int = 0):
        """The module that defines what `path` (as written in `here`) names, or None if outside."""
        if depth > 20 or not path:
            return None
        base = () if here == ("<bin>",) else here
        head, rest = path[0], path[1:]
        if head == "crate":
            mod = ()
        elif head == "super":
            mod = base[:-1]
            while rest and rest[0] == "super":
                mod, rest = mod[:-1], rest[1:]
        elif head == "self":
            mod = base
        elif self.is_module(base + (head,)):
            mod, rest = base + (head,), rest
        else:
            return None  # another crate or the prelude
        if here == ("<bin>",) and head == "crate":
            return None
        while rest and self.is_module(mod + (rest[0],)):
            mod, rest = mod + (rest[0],), rest[1:]
        if not rest or rest[0] == "*" or rest[0] in self.items.get(mod, ()):
            return mod
        name = rest[0]
        if name in self.reexports.get(mod, {}):
            target = self.reexports[mod][name]
            return self.resolve(mod, target, depth + 1)  # None: re-exported from outside
        return mod

    def edges(self) -> dict[tuple[str, ...], set[tuple[str, ...]]]:
        g: dict[tuple[str, ...], set[tuple[str, ...]]] = {m: set() for m in self.files}
        for m, t in self.text.items():
            paths = []
            for u in USE.finditer(t):
                paths.extend(expand(u.group(1)))
            no_use = USE.sub("", t)
            paths.extend(p.split("::") for p in INLINE.findall(no_use))
            for p in paths:
                target = self.resolve(m, p)
                if target is not None and target != m and target in self.files:
                    g[m].add(target)
        return g


def cycles(g):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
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
    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def workspace_crates(root: Path) -> list[str]:
    """The member crates of the workspace at `root` (its Cargo.toml's `[workspace] members`)."""
    with open(root / "Cargo.toml", "rb") as f:
        return list(tomllib.load(f)["workspace"]["members"])


def name(m: tuple[str, ...]) -> str:
    return "::".join(m) if m else "(crate root)"


def main(argv: list[str]) -> int:
    root = Path(__file__).resolve().parents[2]
    bad = 0
    for crate in argv or workspace_crates(root):
        c = Crate(root / crate)
        g = c.edges()
        found = cycles(g)
        n_edges = sum(len(v) for v in g.values())
        print(f"{crate}: {len(g)} modules, {n_edges} edges, {len(found)} cycles")
        for comp in found:
            bad += 1
            print("  cycle:", ", ".join(name(m) for m in comp))
            for a in comp:
                for b in sorted(g[a]):
                    if b in comp:
                        print(f"    {name(a)} -> {name(b)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
