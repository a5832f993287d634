"""Success by region of the static world, from the start maps of run folders.

Usage: python3 regions.py RUN_DIR [RUN_DIR ...]
Regions (our static world: horizontal leg y = 61 from x = 8 to the corner at
x = 45, vertical leg x = 45 up to y = 8, target y = 30..32): `horizontal far`
(starts with y >= 58 and x < 27: the leg's left half), `horizontal near`
(y >= 58, x >= 27: its right half, up to the corner), `vertical below` (y < 58,
below the target), `vertical above` (above the target). Each cell: success mean
over the starts of the region and the seeds, and in brackets the number of seeds
whose success in the region is at least 0.5. `Table III` is the share of seeds
with success >= 0.5 on both the `above` and `below` test sets, as the `table3`
experiment counts it (the report: 100% for prop. replay + a.h.).
"""
import glob, json, sys

def region(x, y):
    if y >= 58:
        return 'horizontal far' if x < 27 else 'horizontal near'
    return 'vertical above' if y < 30 else 'vertical below'

NAMES = ['horizontal far', 'horizontal near', 'vertical below', 'vertical above']
print('| run | seeds | every start | ' + ' | '.join(NAMES) + ' | Table III |')
print('|---|---|---|' + '---|' * len(NAMES) + '---|')
for d in sys.argv[1:]:
    per_seed = []
    both = 0
    for f in sorted(glob.glob(f'{d}/seeds/*.json')):
        r = json.load(open(f))
        fs = r['final_scores']
        both += fs['above']['success'] >= 0.5 and fs['below']['success'] >= 0.5
        m = r.get('start_map')
        if not m:
            continue
        acc = {}
        cells = [(x, y, c) for y, row in enumerate(m['rows']) for x, c in enumerate(row) if c in '01']
        for x, y, c in cells:
            a = acc.setdefault(region(x, y), [0, 0])
            a[0] += c == '1'
            a[1] += 1
        tot = sum(c == '1' for _, _, c in cells) / len(cells)
        per_seed.append((tot, {k: v[0] / v[1] for k, v in acc.items()}))
    if not per_seed:
        continue
    n = len(per_seed)
    cells = []
    for r in NAMES:
        vals = [s[1][r] for s in per_seed]
        cells.append(f'{sum(vals) / n:.2f} ({sum(v >= 0.5 for v in vals)}/{n})')
    every = sum(s[0] for s in per_seed) / n
    print(f'| {d.rstrip("/").split("/")[-1]} | {n} | {every:.2f} | ' + ' | '.join(cells) + f' | {both}/{n} |')
