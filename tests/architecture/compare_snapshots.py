"""Compares two folders written by snapshot.sh (before and after a refactoring, issue 17).

Exported benchmark problems (bench/*.json) must be identical in every field but the wall-clock
times (`solve_ms` and the like, which differ run to run); the closed loops' per-step CSVs
(run/seed_*/P*.csv) identical in every column but those times. Prints one line per file and
exits 1 if anything differs.

    python tests/architecture/compare_snapshots.py BEFORE AFTER [--allow KIND ...]

`--allow` names exported kinds changed on purpose (a drift fix named in the commit): they are
reported, not counted.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import sys
from pathlib import Path

# A field or column that holds a wall-clock time: `solve_ms`, `solve_time_s:<agent>`,
# `wall_time_s`, `elapsed_ms`... (`time_s`, the run time an instance is taken at, is data).
TIMING = re.compile(r"(_ms$|solve_time|wall|elapsed)")


def is_timing(name: str) -> bool:
    return bool(TIMING.search(name))


def without_timings(value):
    """`value` (parsed JSON) with every timing field left out, at any depth."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if not is_timing(k)}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def json_differences(a, b, path="", out=None, limit=5):
    out = [] if out is None else out
    if len(out) >= limit:
        return out
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            json_differences(a.get(k), b.get(k), f"{path}.{k}", out, limit)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            json_differences(x, y, f"{path}[{i}]", out, limit)
    elif a != b:
        out.append(f"{path}: {str(a)[:80]} -> {str(b)[:80]}")
    return out


def compare_exports(before: Path, after: Path, allowed: set[str]) -> int:
    bad = 0
    names = sorted({p.name for p in (before / "bench").glob("*.json")} | {p.name for p in (after / "bench").glob("*.json")})
    for name in names:
        fa, fb = before / "bench" / name, after / "bench" / name
        if not fa.exists() or not fb.exists():
            print(f"bench/{name}: only in {'after' if fb.exists() else 'before'}")
            bad += 1
            continue
        if fa.read_bytes() == fb.read_bytes():
            print(f"bench/{name}: byte-identical")
            continue
        ja, jb = without_timings(json.loads(fa.read_text())), without_timings(json.loads(fb.read_text()))
        if ja == jb:
            print(f"bench/{name}: identical but for wall-clock times")
            continue
        diffs = json_differences(ja, jb)
        kind = name.removesuffix(".json")
        tag = "changed (allowed drift fix)" if kind in allowed else "DIFFERENT"
        print(f"bench/{name}: {tag}: {diffs}")
        bad += kind not in allowed
    return bad


def compare_csvs(before: Path, after: Path) -> int:
    bad = 0
    files = sorted(p.relative_to(before) for p in before.glob("run/seed_*/*.csv"))
    if not files:
        print("no closed-loop CSVs in", before)
        return 1
    for rel in files:
        fa, fb = before / rel, after / rel
        if not fb.exists():
            print(f"{rel}: missing after")
            bad += 1
            continue
        ra, rb = list(csv.reader(fa.open())), list(csv.reader(fb.open()))
        if ra[0] != rb[0]:
            print(f"{rel}: header differs")
            bad += 1
            continue
        keep = [i for i, n in enumerate(ra[0]) if not is_timing(n)]
        diffs = [
            (k, ra[0][i], ra[k][i], rb[k][i])
            for k in range(1, min(len(ra), len(rb)))
            for i in keep
            if ra[k][i] != rb[k][i]
        ]
        same = not diffs and len(ra) == len(rb)
        print(
            f"{rel}: {len(ra) - 1} rows, {len(keep)} of {len(ra[0])} columns compared:",
            "identical" if same else f"DIFFERENT {diffs[:3]} (rows {len(ra)} vs {len(rb)})",
        )
        bad += not same
    return bad


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--allow", nargs="*", default=[])
    args = ap.parse_args(argv)
    bad = compare_exports(args.before, args.after, set(args.allow))
    bad += compare_csvs(args.before, args.after)
    print("identical" if not bad else f"{bad} files differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
