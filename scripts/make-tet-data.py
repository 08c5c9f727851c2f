#!/usr/bin/env python3
"""Makes the small tetrahedral test grids in tests/data/tet/ (doc/irregular.md, "Test data").

  bunny: tests/data/bunny.ply decimated by vertex clustering on an 11-cell grid (the longest
         side of the bounding box in 11 cells, each cell's vertices replaced by their mean,
         collapsed and repeated triangles dropped), written as OFF, meshed with Debian's
         tetgen 1.5 (`tetgen -pqQ bunny.off`); scalar = distance to the decimated surface.
         Written as TetGen .node (scalar as attribute 0) / .ele and as binary VTK.
  box:   the unit cube with a cubic cavity [0.35, 0.65]^3 (a hole, not connected to the
         outside), `tetgen -pqa0.004Q box.poly`; scalar = distance to the cube's centre.
         Written as ASCII VTK.

  large: (--large OUT.vtk) the full-resolution bunny, `tetgen -pqQ` (about 470,000 cells),
         scalar = distance to the nearest vertex of the bunny's surface, binary VTK: the
         benchmark grid of scripts/bench-tet-peer.sh (not shipped).

Usage: scripts/make-tet-data.py OUTDIR          (needs tetgen on PATH; a few seconds)
       scripts/make-tet-data.py --large OUT.vtk (about a minute)"""
import math, os, struct, subprocess, sys, tempfile

def read_ply(path):
    d = open(path, 'rb').read()
    h = d.index(b'end_header\n') + len('end_header\n')
    head = d[:h].decode().split('\n')
    nv = int([l for l in head if l.startswith('element vertex')][0].split()[2])
    nf = int([l for l in head if l.startswith('element face')][0].split()[2])
    V = [struct.unpack_from('<3f', d, h + 12 * i) for i in range(nv)]
    off, F = h + 12 * nv, []
    for _ in range(nf):
        F.append(struct.unpack_from('<3i', d, off + 1))
        off += 13
    return V, F

def cluster(V, F, res):
    lo = [min(v[a] for v in V) for a in range(3)]
    s = max(max(v[a] for v in V) - lo[a] for a in range(3)) / res
    key, acc, vmap = {}, {}, []
    for v in V:
        k = tuple(int((v[a] - lo[a]) / s) for a in range(3))
        if k not in key:
            key[k] = len(key)
            acc[key[k]] = [0.0, 0.0, 0.0, 0]
        a = acc[key[k]]
        for j in range(3): a[j] += v[j]
        a[3] += 1
        vmap.append(key[k])
    P = [(a[0] / a[3], a[1] / a[3], a[2] / a[3]) for _, a in sorted(acc.items())]
    seen, T = set(), []
    for f in F:
        t = tuple(vmap[x] for x in f)
        if len(set(t)) < 3 or tuple(sorted(t)) in seen: continue
        seen.add(tuple(sorted(t)))
        T.append(t)
    used = sorted(set(x for t in T for x in t))
    re = {u: i for i, u in enumerate(used)}
    return [P[u] for u in used], [tuple(re[x] for x in t) for t in T]

def sub(a, b): return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
def dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

def point_tri(p, a, b, c):
    """Distance from p to triangle abc (closest-point regions)."""
    ab, ac, ap = sub(b, a), sub(c, a), sub(p, a)
    d1, d2 = dot(ab, ap), dot(ac, ap)
    if d1 <= 0 and d2 <= 0: q = a
    else:
        bp = sub(p, b); d3, d4 = dot(ab, bp), dot(ac, bp)
        cp = sub(p, c); d5, d6 = dot(ab, cp), dot(ac, cp)
        vc, vb, va = d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4
        if d3 >= 0 and d4 <= d3: q = b
        elif d6 >= 0 and d5 <= d6: q = c
        elif vc <= 0 and d1 >= 0 and d3 <= 0:
            t = d1 / (d1 - d3); q = (a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2])
        elif vb <= 0 and d2 >= 0 and d6 <= 0:
            t = d2 / (d2 - d6); q = (a[0] + t * ac[0], a[1] + t * ac[1], a[2] + t * ac[2])
        elif va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
            t = (d4 - d3) / ((d4 - d3) + (d5 - d6)); bc = sub(c, b)
            q = (b[0] + t * bc[0], b[1] + t * bc[1], b[2] + t * bc[2])
        else:
            den = 1.0 / (va + vb + vc); v, w = vb * den, vc * den
            q = tuple(a[k] + ab[k] * v + ac[k] * w for k in range(3))
    d = sub(p, q)
    return math.sqrt(dot(d, d))

def run_tetgen(args, path):
    subprocess.run(['tetgen'] + args + [path], check=True, stdout=subprocess.DEVNULL)
    stem = path.rsplit('.', 1)[0] + '.1'
    nodes = [l.split() for l in open(stem + '.node') if l.strip() and not l.startswith('#')]
    eles = [l.split() for l in open(stem + '.ele') if l.strip() and not l.startswith('#')]
    base = int(nodes[1][0])
    P = [tuple(float(x) for x in r[1:4]) for r in nodes[1:]]
    C = [tuple(int(x) - base for x in r[1:5]) for r in eles[1:]]
    return P, C

def write_tetgen(stem, P, S, C):
    with open(stem + '.node', 'w') as o:
        o.write('# made by scripts/make-tet-data.py; attribute 0: the scalar\n')
        o.write('%d 3 1 0\n' % len(P))
        for i, (p, s) in enumerate(zip(P, S)):
            o.write('%d %.9g %.9g %.9g %.9g\n' % (i, p[0], p[1], p[2], s))
    with open(stem + '.ele', 'w') as o:
        o.write('%d 4 0\n' % len(C))
        for i, c in enumerate(C): o.write('%d %d %d %d %d\n' % ((i,) + c))

def write_vtk(path, P, S, C, binary, title):
    with open(path, 'wb') as o:
        o.write(('# vtk DataFile Version 3.0\n%s\n%s\nDATASET UNSTRUCTURED_GRID\n'
                 % (title, 'BINARY' if binary else 'ASCII')).encode())
        o.write(('POINTS %d float\n' % len(P)).encode())
        if binary:
            o.write(b''.join(struct.pack('>3f', *p) for p in P) + b'\n')
        else:
            o.write(''.join('%.9g %.9g %.9g\n' % p for p in P).encode())
        o.write(('CELLS %d %d\n' % (len(C), 5 * len(C))).encode())
        if binary: o.write(b''.join(struct.pack('>5i', 4, *c) for c in C) + b'\n')
        else: o.write(''.join('4 %d %d %d %d\n' % c for c in C).encode())
        o.write(('CELL_TYPES %d\n' % len(C)).encode())
        if binary: o.write(struct.pack('>%di' % len(C), *([10] * len(C))) + b'\n')
        else: o.write(''.join('10\n' for _ in C).encode())
        o.write(('POINT_DATA %d\nSCALARS dist float 1\nLOOKUP_TABLE default\n' % len(P)).encode())
        if binary: o.write(struct.pack('>%df' % len(S), *S) + b'\n')
        else: o.write(''.join('%.9g\n' % s for s in S).encode())

def box_poly(path):
    a, b = 0.35, 0.65
    V = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
    V += [(x, y, z) for z in (a, b) for y in (a, b) for x in (a, b)]
    quads = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    with open(path, 'w') as o:
        o.write('16 3 0 0\n')
        for i, v in enumerate(V): o.write('%d %g %g %g\n' % ((i,) + v))
        o.write('12 0\n')
        for off in (0, 8):
            for q in quads: o.write('1\n4 %d %d %d %d\n' % tuple(x + off for x in q))
        o.write('1\n0 0.5 0.5 0.5\n')

def nearest_vertex_dist(P, Q):
    """Distance from each point of Q to the nearest point of P (uniform grid, ring search)."""
    lo = [min(p[a] for p in P) for a in range(3)]
    hi = [max(p[a] for p in P) for a in range(3)]
    h = max(hi[a] - lo[a] for a in range(3)) / 64.0
    grid = {}
    for p in P:
        grid.setdefault(tuple(int((p[a] - lo[a]) / h) for a in range(3)), []).append(p)
    out = []
    for q in Q:
        c = [int((q[a] - lo[a]) / h) for a in range(3)]
        best, r = float('inf'), 0
        while True:
            for i in range(c[0] - r, c[0] + r + 1):
                for j in range(c[1] - r, c[1] + r + 1):
                    for k in range(c[2] - r, c[2] + r + 1):
                        if max(abs(i - c[0]), abs(j - c[1]), abs(k - c[2])) != r: continue
                        for p in grid.get((i, j, k), ()):
                            d = (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2
                            if d < best: best = d
            if best < float('inf') and math.sqrt(best) <= r * h: break
            r += 1
        out.append(math.sqrt(best))
    return out

def large(path):
    here = os.path.dirname(os.path.abspath(__file__))
    tmp = tempfile.mkdtemp()
    V, F = read_ply(os.path.join(here, '..', 'tests', 'data', 'bunny.ply'))
    off = os.path.join(tmp, 'bunny.off')
    with open(off, 'w') as o:
        o.write('OFF\n%d %d 0\n' % (len(V), len(F)))
        for p in V: o.write('%.9g %.9g %.9g\n' % p)
        for t in F: o.write('3 %d %d %d\n' % t)
    N, C = run_tetgen(['-pqQ'], off)
    S = nearest_vertex_dist(V, N)
    write_vtk(path, N, S, C, True, 'bunny, full resolution, distance to the nearest surface vertex')
    print('large bunny: %d points, %d cells' % (len(N), len(C)))

def main():
    if sys.argv[1] == '--large':
        return large(sys.argv[2])
    out = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    tmp = tempfile.mkdtemp()
    V, F = read_ply(os.path.join(here, '..', 'tests', 'data', 'bunny.ply'))
    P, T = cluster(V, F, 11)
    off = os.path.join(tmp, 'bunny.off')
    with open(off, 'w') as o:
        o.write('OFF\n%d %d 0\n' % (len(P), len(T)))
        for p in P: o.write('%.9g %.9g %.9g\n' % p)
        for t in T: o.write('3 %d %d %d\n' % t)
    N, C = run_tetgen(['-pqQ'], off)
    S = [min(point_tri(p, P[t[0]], P[t[1]], P[t[2]]) for t in T) for p in N]
    write_tetgen(os.path.join(out, 'bunny'), N, S, C)
    write_vtk(os.path.join(out, 'bunny.vtk'), N, S, C, True, 'bunny, distance to surface')
    poly = os.path.join(tmp, 'box.poly')
    box_poly(poly)
    N, C = run_tetgen(['-pqa0.004Q'], poly)
    S = [math.sqrt(sum((p[k] - 0.5) ** 2 for k in range(3))) for p in N]
    write_vtk(os.path.join(out, 'box.vtk'), N, S, C, False, 'box with a cavity, distance to centre')
    print('bunny: %d points, %d cells' % (len(N), len(C)))

if __name__ == '__main__':
    main()
