"""Rewrites the start maps of seed files written on 2026-12-12 before the format
change (commit 7b5467c) from {"starts": [[x, y], ...], "success": "0101..."} to
{"rows": [...]}: one string per map row, `1` reached, `0` not, `.` not a start.
Only the start_map block changes; every other byte of a file stays as it was.
Usage: python3 convert_start_maps.py WIDTH HEIGHT SEED_FILE...
"""
import json, os, sys

w, h = int(sys.argv[1]), int(sys.argv[2])
for f in sys.argv[3:]:
    text = open(f).read()
    d = json.loads(text)
    m = d.get('start_map')
    if not m or 'rows' in m:
        continue
    grid = [['.'] * w for _ in range(h)]
    assert len(m['starts']) == len(m['success'])
    for (x, y), c in zip(m['starts'], m['success']):
        grid[y][x] = c
    key = '\n  "start_map": {'
    i = text.index(key)
    assert text.rstrip().endswith('}') and list(d)[-1] == 'start_map'
    world = json.dumps(m['world'], indent=2).replace('\n', '\n    ')
    rows = ',\n'.join(f'      "{"".join(r)}"' for r in grid)
    block = f'{key}\n    "world": {world},\n    "rows": [\n{rows}\n    ]\n  }}\n}}'
    new = text[:i] + block + ('\n' if text.endswith('\n') else '')
    assert json.loads(new)['start_map']['rows'] == [''.join(r) for r in grid]
    tmp = f + '.tmp'
    open(tmp, 'w').write(new)
    os.replace(tmp, f)
