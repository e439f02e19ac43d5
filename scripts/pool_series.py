"""Pool the time series of independent runs (seeds) of one scene into the
series of one system made of all their cells side by side: at each time
the clusters add up, the mean radius is the mean over all clusters (each
run's `mean_radius` weighted by its `clusters`), the columns `resting`,
`flying` and `in_clusters` (where all runs have them) add up and `largest`
is the largest of all. `edgran coarsening` reads the
result like any series, so that N(t) of several small cells can be fitted
with the statistics of a larger one.

usage: python3 scripts/pool_series.py OUT.csv SERIES1.csv SERIES2.csv [...]

The runs must share their sampling (the same `t` column, row by row); the
pooled series stops at the shortest run. Series of `edgran run --series`
and tables of snapshot rows (`t,clusters,mean_radius,...`) both work.
"""
import csv
import sys


def read(path):
    with open(path, newline='') as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith('#'))]
    for key in ('t', 'clusters', 'mean_radius'):
        if rows and key not in rows[0]:
            raise SystemExit(f'{path}: no column `{key}`')
    return rows


if len(sys.argv) < 4:
    raise SystemExit(__doc__)
out, paths = sys.argv[1], sys.argv[2:]
runs = [read(p) for p in paths]
length = min(len(r) for r in runs)
summed = [k for k in ('resting', 'flying', 'in_clusters') if all(k in r[0] for r in runs if r)]
largest = all('largest' in r[0] for r in runs if r)
with open(out, 'w', newline='') as f:
    w = csv.writer(f, lineterminator='\n')
    f.write(f'# pooled from {len(paths)} runs: {" ".join(paths)}\n')
    w.writerow(['t', 'clusters', 'mean_radius'] + summed + (['largest'] if largest else []))
    for k in range(length):
        rows = [r[k] for r in runs]
        times = {r['t'] for r in rows}
        if len(times) != 1:
            raise SystemExit(f'row {k + 2}: the runs are sampled at different times {sorted(times)}')
        n = [float(r['clusters']) for r in rows]
        radius = sum(float(r['mean_radius']) * c for r, c in zip(rows, n)) / sum(n) if sum(n) > 0 else 0.0
        w.writerow([rows[0]['t'], int(sum(n)), repr(radius)]
                   + [sum(int(r[k]) for r in rows) for k in summed]
                   + ([max(int(r['largest']) for r in rows)] if largest else []))
