"""Compares two per-step CSVs of `ies run` / `ies federate` column by column.

    python tests/federate/compare_csv.py A/P1.csv B/P1.csv

Prints the rows and columns compared, the columns that differ and the largest absolute
difference of each; the solve-time columns (wall-clock) are left out. Exit status 0 when every
other column is equal as text (bit for bit: the CSV writes shortest round-trip f64), 1 else.
"""

import csv
import sys


def main(a: str, b: str) -> int:
    with open(a, newline="") as fa, open(b, newline="") as fb:
        ra, rb = list(csv.reader(fa)), list(csv.reader(fb))
    if ra[0] != rb[0]:
        print("headers differ")
        return 1
    header = ra[0]
    if len(ra) != len(rb):
        print(f"{len(ra) - 1} rows vs {len(rb) - 1}")
        return 1
    cols = [i for i, h in enumerate(header) if not h.startswith("solve_time_s:")]
    worst = {}
    equal = 0
    for x, y in zip(ra[1:], rb[1:]):
        for i in cols:
            if x[i] == y[i]:
                equal += 1
                continue
            try:
                d = abs(float(x[i]) - float(y[i]))
            except ValueError:
                d = float("inf")
            worst[header[i]] = max(worst.get(header[i], 0.0), d)
    n = (len(ra) - 1) * len(cols)
    print(f"{len(ra) - 1} rows x {len(cols)} columns (solve times left out): {equal} of {n} values equal")
    for h, d in sorted(worst.items()):
        print(f"  {h}: max |difference| {d:.3g}")
    return 0 if not worst else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
