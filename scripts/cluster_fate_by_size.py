"""What happened to each cluster between two states of one run, grouped by
its size at the first: the measured escape to the gas, the capture from it
and the net change of size (the sign of a cluster's growth against its
size is the signature of ripening: small clusters shrink, large ones grow).

usage: python3 scripts/cluster_fate_by_size.py EARLY.csv LATE.csv FREQUENCY_HZ [REACH] [INTERVAL_S]

Both files are snapshots of the same run (same grains, same order). Resting
grains are those at z = a with zero velocity; clusters join grains whose
centres lie within (1 + REACH) contact distances (default 0.1, the
analysis' default reach), in
the periodic box of the file's `# box` line. Per cluster of the early state:
`lost` counts its grains that fly in the late state, `escape` is that per
perimeter grain (fewer than 6 contacts) and per half-period of the field;
its heir is the late cluster holding most of its grains (none if all left),
`growth` the heir's size minus its own (mergers included), `net gas
exchange` the heir's gain from the gas (credited to its main ancestor only)
minus the cluster's loss to the gas (mergers excluded). Per late cluster, `gained` counts its
grains that flew in the early state.

The interval between the states comes from their `# time` lines. A run
continued from a state starts its clock at 0 again, so for a pair of states
from two runs give the interval (s) as INTERVAL_S.
"""
import sys, collections


def read(path):
    box = None
    rows = []
    header = None
    for line in open(path):
        if line.startswith('#'):
            if line.startswith('# box ='):
                box = [float(v) for v in line.split('=')[1].split()[:2]]
            continue
        if header is None:
            header = line.strip().split(',')
            continue
        rows.append(dict(zip(header, line.strip().split(','))))
    return rows, box


def clusters(rows, box, reach_fraction):
    a = float(rows[0]['radius'])
    sig = 2 * a
    rest = [i for i, r in enumerate(rows)
            if abs(float(r['z']) - a) < 1e-12 and float(r['vz']) == 0 and float(r['vx']) == 0]
    pos = {i: (float(rows[i]['x']), float(rows[i]['y'])) for i in rest}
    reach = (1 + reach_fraction) * sig
    nx, ny = int(box[0] // reach), int(box[1] // reach)
    wx, wy = box[0] / nx, box[1] / ny
    home = {i: (int(pos[i][0] / wx) % nx, int(pos[i][1] / wy) % ny) for i in rest}
    grid = collections.defaultdict(list)
    for i in rest:
        grid[home[i]].append(i)
    adj = {i: [] for i in rest}
    for i in rest:
        cx, cy = home[i]
        near = set()
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                near.update(grid.get(((cx + dx) % nx, (cy + dy) % ny), []))
        for j in near:
            if j == i:
                continue
            ddx = pos[j][0] - pos[i][0]
            ddy = pos[j][1] - pos[i][1]
            ddx -= box[0] * round(ddx / box[0])
            ddy -= box[1] * round(ddy / box[1])
            if ddx * ddx + ddy * ddy < reach * reach:
                adj[i].append(j)
    label = {}
    members = []
    for i in rest:
        if i in label:
            continue
        stack = [i]
        label[i] = len(members)
        group = []
        while stack:
            k = stack.pop()
            group.append(k)
            for m in adj[k]:
                if m not in label:
                    label[m] = len(members)
                    stack.append(m)
        members.append(group)
    perimeter = [sum(1 for k in g if len(adj[k]) < 6) for g in members]
    return label, members, perimeter


def time_of(path):
    for line in open(path):
        if line.startswith('# time ='):
            return float(line.split('=')[1])
    raise SystemExit(f'{path}: no "# time =" line in its header')


early, late, freq = sys.argv[1], sys.argv[2], float(sys.argv[3])
reach_fraction = float(sys.argv[4]) if len(sys.argv) > 4 else 0.1
r1, box = read(early)
r2, box2 = read(late)
box = box or box2
if box is None:
    raise SystemExit('no "# box" line in either file')
interval = float(sys.argv[5]) if len(sys.argv) > 5 else time_of(late) - time_of(early)
if not interval > 0:
    raise SystemExit(f'{late} is not later than {early} by their "# time" lines '
                     f'({interval} s; a continued run restarts its clock): give INTERVAL_S')
half_periods = 2 * freq * interval
l1, m1, p1 = clusters(r1, box, reach_fraction)
l2, m2, p2 = clusters(r2, box, reach_fraction)
bins = [(2, 4), (5, 9), (10, 19), (20, 39), (40, 79), (80, 159), (160, 100000)]
# The main ancestor of a late cluster: the early cluster that gave it most
# grains; its gain from the gas is credited to that ancestor only.
given = collections.Counter((l2[k], l1[k]) for k in l1 if k in l2)
ancestor = {}
for (late_c, early_c), n in sorted(given.items()):
    if n > given.get((late_c, ancestor.get(late_c)), 0):
        ancestor[late_c] = early_c
gas_gain = [sum(1 for k in g if k not in l1) for g in m2]
# Clusters of >= 10 grains: merged when at least half of their grains sit
# in a late cluster that also holds at least half of another one's;
# dissolved when fewer than half of their grains rest in any one cluster.
heir_of = {}
dissolved = 0
for c, g in enumerate(m1):
    if len(g) < 10:
        continue
    counts = collections.Counter(l2[k] for k in g if k in l2)
    if counts and counts.most_common(1)[0][1] * 2 >= len(g):
        heir_of[c] = counts.most_common(1)[0][0]
    else:
        dissolved += 1
shared = collections.Counter(heir_of.values())
merged = sum(1 for c, h in heir_of.items() if shared[h] > 1)
merges = sum(n - 1 for n in shared.values() if n > 1)
big_then = sum(1 for g in m1 if len(g) >= 10)
late_big = sum(1 for g in m2 if len(g) >= 10)
acc = collections.defaultdict(lambda: [0, 0, 0, 0.0, 0, 0, 0])
for c, g in enumerate(m1):
    if len(g) < 2:
        continue
    b = next(b for b in bins if b[0] <= len(g) <= b[1])
    lost = sum(1 for k in g if k not in l2)
    heirs = collections.Counter(l2[k] for k in g if k in l2)
    heir = heirs.most_common(1)[0][0] if heirs else None
    growth = (len(m2[heir]) if heir is not None else 0) - len(g)
    x = acc[b]
    x[0] += 1
    x[1] += lost
    x[2] += p1[c]
    x[3] += growth
    x[4] += heir is None or len(m2[heir]) < 2
    x[5] += len(g)
    if heir is not None and ancestor.get(heir) == c:
        x[6] += gas_gain[heir]
gained = collections.defaultdict(lambda: [0, 0])
for c, g in enumerate(m2):
    if len(g) < 2:
        continue
    b = next(b for b in bins if b[0] <= len(g) <= b[1])
    gained[b][0] += 1
    gained[b][1] += sum(1 for k in g if k not in l1)
print(f'# {early} -> {late}: {half_periods:.0f} half-periods, reach {reach_fraction}; '
      f'clusters of >= 10 grains: {big_then} then, {late_big} now; '
      f'{merged} merged ({merges} fewer by merging), {dissolved} dissolved '
      f'(kept under half their grains)')
print('# early size  clusters  grains  lost  escape/perimeter grain/half-period  '
      'mean growth  vanished  net gas exchange per cluster | late clusters  gained per cluster')
for b in bins:
    x = acc.get(b)
    g = gained.get(b, [0, 0])
    if not x and not g[0]:
        continue
    x = x or [0, 0, 0, 0.0, 0, 0, 0]
    net = (x[6] - x[1]) / max(1, x[0])
    esc = x[1] / max(1, x[2]) / half_periods
    mean_growth = x[3] / max(1, x[0])
    print(f'{b[0]}-{b[1]}  {x[0]}  {x[5]}  {x[1]}  {esc:.3g}  {mean_growth:+.1f}  {x[4]}  {net:+.1f} | '
          f'{g[0]}  {g[1] / max(1, g[0]):.1f}')
