"""The layouts table of RESULTS.md, from layouts.json and the run folders, sorted
by path length; then the mean and range of each column and how many layouts
reach 0.8."""
import json
L = json.load(open('layouts.json'))
def score(run, d):
    try:
        s = json.load(open(f'runs/{run}-{d}/summary.json'))['sets'][d]
    except FileNotFoundError:
        return None
    return s['success_mean'], s['success_std']
def fmt(v):
    return '-' if v is None else f'{v[0]:.2f} ± {v[1]:.2f}'
rows = []
for o in L:
    d = f"w{o['id']:02}"
    cells = o['L'] + o['a'] + o['b'] + 4
    rows.append((cells, d, o, score('best', d), score('l2e5', d), score('l2sum', d)))
rows.sort(key=lambda r: (r[0], r[1]))
print('| layout | path cells | L / a / b | margins (left, right, top, bottom) | mean start distance | `best` (L2 1e-4) | L2 1e-4 / 32 | L2 1e-5 |')
print('|---|---|---|---|---|---|---|---|')
for cells, d, o, b, e5, s in rows:
    m = o['margins']
    print(f"| {d} | {cells} | {o['L']} / {o['a']} / {o['b']} | {m['left']}, {m['right']}, {m['top']}, {m['bottom']} | {o['mean_start_distance']:.1f} | {fmt(b)} | {fmt(s)} | {fmt(e5)} |")
for name, i in [('best', 3), ('L2 1e-4 / 32', 5), ('L2 1e-5', 4)]:
    v = [r[i][0] for r in rows if r[i] is not None]
    if v:
        print(f'{name}: {len(v)} layouts, mean {sum(v)/len(v):.2f}, range {min(v):.2f}-{max(v):.2f}, >= 0.8: {sum(x >= 0.8 for x in v)}')
for lo, hi in [(0, 75), (75, 90), (90, 200)]:
    g = [r for r in rows if lo <= r[0] < hi and r[3] is not None]
    if g:
        sums = [r[5][0] for r in g if r[5] is not None]
        print(f'path {lo}-{hi - 1} cells: {len(g)} layouts, best mean {sum(r[3][0] for r in g)/len(g):.2f}, '
              f'L2 1e-4 / 32 mean {sum(sums)/max(len(sums), 1):.2f}')
