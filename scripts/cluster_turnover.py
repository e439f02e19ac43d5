#!/usr/bin/env python3
"""Grains exchanged between clusters and gas between two snapshots.

Usage: cluster_turnover.py STATE_EARLY.csv STATE_LATE.csv [--box L] [--reach 0.1]

Both files are `run.snapshots` state CSVs of the same run (rows in grain
order). A grain rests when z equals its radius and its velocity is zero;
resting grains are connected when their centres lie within
(a_i + a_j)(1 + reach) in the periodic plane, as in `edgran clusters`.
Prints how many grains in clusters (2 or more) at the early time are in
clusters, resting alone, or flying at the late time, and how many grains
in clusters at the late time were flying at the early time.
"""
import argparse
import csv


def load(path):
    rows = [line for line in open(path) if not line.startswith("#")]
    return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(rows)]


def clustered(grains, box, reach):
    rest = [i for i, g in enumerate(grains)
            if g["z"] == g["radius"] and g["vx"] == g["vy"] == g["vz"] == 0.0]
    parent = {i: i for i in rest}

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for n, i in enumerate(rest):
        for j in rest[n + 1:]:
            dx = (grains[j]["x"] - grains[i]["x"] + box / 2) % box - box / 2
            dy = (grains[j]["y"] - grains[i]["y"] + box / 2) % box - box / 2
            d = (grains[i]["radius"] + grains[j]["radius"]) * (1 + reach)
            if dx * dx + dy * dy <= d * d:
                parent[root(i)] = root(j)
    size = {}
    for i in rest:
        size[root(i)] = size.get(root(i), 0) + 1
    return set(rest), {i for i in rest if size[root(i)] >= 2}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("early")
    p.add_argument("late")
    p.add_argument("--box", type=float, default=7e-3)
    p.add_argument("--reach", type=float, default=0.1)
    a = p.parse_args()
    r0, c0 = clustered(load(a.early), a.box, a.reach)
    r1, c1 = clustered(load(a.late), a.box, a.reach)
    print(f"in clusters early: {len(c0)}; late: in clusters {len(c0 & c1)}, "
          f"resting alone {len((c0 & r1) - c1)}, flying {len(c0 - r1)}")
    print(f"in clusters late: {len(c1)}; of them flying early: {len(c1 - r0)}")


if __name__ == "__main__":
    main()
