#!/usr/bin/env python3
"""Tiles an edgran state CSV k x k times in the plane: a cell of the same
coverage and k^2 times the area and the grains (the scaling runs of
docs/performance.md, "The letter's workloads").

    scripts/tile_state.py STATE.csv K OUT.csv
"""
import sys


def main():
    src, k, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    header, rows, box = [], [], None
    with open(src) as f:
        for line in f:
            if line.startswith("#"):
                header.append(line)
                if line.startswith("# box"):
                    box = [float(x) for x in line.split("=")[1].split()]
            elif line.startswith("x,"):
                columns = line
            else:
                rows.append(line.rstrip("\n").split(","))
    lx, ly, lz = box
    with open(out, "w") as f:
        for line in header:
            if line.startswith("# box"):
                line = f"# box = {lx * k!r} {ly * k!r} {lz!r}\n"
            elif line.startswith("# grains"):
                line = f"# grains = {len(rows) * k * k}\n"
            elif line.startswith("# resting"):
                n = int(line.split("=")[1])
                line = f"# resting = {n * k * k}\n"
            f.write(line)
        f.write(columns)
        for a in range(k):
            for b in range(k):
                for r in rows:
                    x, y = float(r[0]) + a * lx, float(r[1]) + b * ly
                    f.write(",".join([repr(x), repr(y)] + r[2:]) + "\n")


if __name__ == "__main__":
    main()
