import zlib, struct, sys
rows=[l.rstrip('\n') for l in open('static.txt') if l.strip()]
def png(rows, out):
    h=len(rows); w=len(rows[0])
    lv={'.':0,'#':128,'T':255}
    raw=b''.join(b'\x00'+bytes(lv[c] for c in r) for r in rows)
    def chunk(t,d): return struct.pack('>I',len(d))+t+d+struct.pack('>I',zlib.crc32(t+d)&0xffffffff)
    data=b'\x89PNG\r\n\x1a\n'+chunk(b'IHDR',struct.pack('>IIBBBBB',w,h,8,0,0,0,0))+chunk(b'IDAT',zlib.compress(raw,9))+chunk(b'IEND',b'')
    open(out,'wb').write(data)
for ty in [int(a) for a in sys.argv[1:]]:
    g=[list(r.replace('T','#')) for r in rows]
    for y in range(ty,ty+3):
        assert g[y][45]=='#', (y)
        g[y][45]='T'
    png([''.join(r) for r in g], f'static-target-y{ty}.png')
