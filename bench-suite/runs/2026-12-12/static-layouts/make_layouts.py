"""Plausible reconstructions of the report's Fig. 1 (its coordinates are not given).

Family: a 70 x 70 world with one L-shaped path (1 px wide, 4-connected): a
vertical leg with a 3-pixel target, a corner at one end of it and a horizontal
leg. By the task's symmetries (mirror left/right, flip up/down) only four
lengths matter: L (horizontal leg), a (corner to target), b (target to the free
end of the vertical leg), plus where the L sits in the map. Constraints from the
report: path on both sides of the target on the vertical line (areas 1 and 2 of
Fig. 6: a, b >= 8) and a mean shortest start distance of 30 (+-3) over all valid
starts (IV-A). Drawn with Python's random.Random(SEED), so the set is fixed.
Usage: python3 make_layouts.py N SEED  -> wNN/layout-NN.png and layouts.json
"""
import json, os, random, struct, sys, zlib
from collections import deque

S, V = 70, 7

def png(grid, out):
    raw = b''.join(b'\x00' + bytes(r) for r in grid)
    def chunk(t, d):
        return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
    data = (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', S, S, 8, 0, 0, 0, 0))
            + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b''))
    tmp = out + '.tmp'
    open(tmp, 'wb').write(data)
    os.replace(tmp, out)

def world(x, top, bottom, L, t):
    """vertical leg x, rows top..bottom, corner at the bottom, horizontal leg to the left; target rows t..t+2"""
    g = [[0] * S for _ in range(S)]
    for y in range(top, bottom + 1):
        g[y][x] = 128
    for xx in range(x - L, x + 1):
        g[bottom][xx] = 128
    for y in range(t, t + 3):
        g[y][x] = 255
    return g

def mean_start_distance(g):
    dist = [[None] * S for _ in range(S)]
    q = deque()
    for y in range(S):
        for x in range(S):
            if g[y][x] == 255:
                dist[y][x] = 0
                q.append((x, y))
    while q:
        x, y = q.popleft()
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            u, v = x + dx, y + dy
            if 0 <= u < S and 0 <= v < S and dist[v][u] is None:
                dist[v][u] = dist[y][x] + 1
                q.append((u, v))
    h = V // 2
    ds = []
    for y in range(S):
        for x in range(S):
            cells = [g[v][u] for v in range(y - h, y + h + 1) for u in range(x - h, x + h + 1)
                     if 0 <= u < S and 0 <= v < S]
            if 128 in cells and 255 not in cells:
                ds.append(dist[y][x])
    return sum(ds) / len(ds), len(ds)

def main():
    n, seed = int(sys.argv[1]), int(sys.argv[2])
    rng = random.Random(seed)
    out = []
    while len(out) < n:
        L = rng.randint(10, 60)
        a = rng.randint(8, 58)
        b = rng.randint(8, 58)
        height = a + 3 + b  # rows from the free end to the corner
        if height > S - 5 or L > S - 5:
            continue
        bottom = rng.randint(height + 2, S - 3)   # at least 2 px margin
        top = bottom - height
        x = rng.randint(L + 2, S - 3)
        t = top + b
        g = world(x, top, bottom, L, t)
        m, k = mean_start_distance(g)
        if not 27 <= m <= 33:
            continue
        i = len(out)
        d = f'w{i:02}'
        os.makedirs(d, exist_ok=True)
        png(g, f'{d}/layout-{i:02}.png')
        out.append(dict(id=i, L=L, a=a, b=b, x=x, top=top, bottom=bottom,
                        margins=dict(left=x - L, right=S - 1 - x, top=top, bottom=S - 1 - bottom),
                        mean_start_distance=round(m, 2), valid_starts=k))
    json.dump(out, open('layouts.json', 'w'), indent=1)
    for o in out:
        print(o)

main()
