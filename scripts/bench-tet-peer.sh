#!/usr/bin/env bash
# The tetrahedral renderer (LSRC, sampled and pre-integrated) against VTK's unstructured-grid
# volume mappers (vtkUnstructuredGridVolumeZSweepMapper and ...RayCastMapper, run by
# scripts/vtk-tet-bench.py under pvpython) on the same scene: camera, transfer function,
# tf_unit, image.  A benchmark, never part of make test.
#
#   scripts/bench-tet-peer.sh [BUILD]     (BUILD defaults to build; run `make` first)
#   env: SIZE (1024), THREADS (1), FRAMES (3), GRID (a .vtk; default: made by
#        scripts/make-tet-data.py --large, the full bunny, ~470k cells, needs tetgen),
#        OUT (doc/bench)
#
# Accuracy yardstick: Mural pre-integrated with pieces of at most mean edge / 16 (opacity
# exact per piece, colour error bounded by the piece's optical depth; doc/irregular.md), the
# same image size.  Every renderer's frame is compared with it by mural-imgdiff (PSNR over
# 8-bit RGBA).  Times, wall clock and CPU: Mural's render_s and first_frame_cpu_s from
# mural-render --stats (median of FRAMES runs), VTK's around Render() (median of FRAMES
# after a warm-up; CPU = the process's).  The chart uses CPU time (shared machines).  Writes
# OUT/tet-vs-vtk.csv and, with gnuplot, OUT/tet-vs-vtk.png (time against PSNR), and prints
# VTK time / Mural time for the fastest Mural point at least as accurate as each VTK mapper.
# Without pvpython or xvfb-run it says so and exits 0.
set -eu
build=${1:-build}
out=${OUT:-doc/bench}
render="$build/bin/mural-render"
diff="$build/bin/mural-imgdiff"
for b in "$render" "$diff"; do
  [ -x "$b" ] || { echo "bench-tet-peer: $b not built (run make)" >&2; exit 1; }
done
if ! command -v pvpython >/dev/null || ! command -v xvfb-run >/dev/null; then
  echo "bench-tet-peer: pvpython or xvfb-run not installed" \
       "(apt-get install -y paraview python3-paraview xvfb); nothing measured"
  exit 0
fi
SIZE=${SIZE:-1024}
THREADS=${THREADS:-1}
FRAMES=${FRAMES:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"
grid=${GRID:-}
if [ -z "$grid" ]; then
  command -v tetgen >/dev/null || { echo "bench-tet-peer: tetgen not installed (apt-get install -y tetgen)" >&2; exit 1; }
  grid="$tmp/bunny-large.vtk"
  python3 scripts/make-tet-data.py --large "$grid"
fi
grid=$(readlink -f "$grid")
# mean edge length and value range of the grid (binary VTK legacy as make-tet-data.py writes)
read -r me vmax < <(python3 - "$grid" <<'EOF'
import math, struct, sys
d = open(sys.argv[1], 'rb').read()
def after(tag, at=0):
    i = d.index(tag, at); j = d.index(b'\n', i); return d[i:j].split(), j + 1
h, p = after(b'POINTS'); n = int(h[1]); P = struct.unpack_from('>%df' % (3 * n), d, p)
h, p = after(b'CELLS', p); m = int(h[1]); C = struct.unpack_from('>%di' % (5 * m), d, p)
h, p = after(b'LOOKUP_TABLE', p); S = struct.unpack_from('>%df' % n, d, p)
tot = 0.0
for c in range(0, 5 * m, 5 * 7):   # every 7th cell is plenty for a mean
    v = C[c + 1:c + 5]
    for a in range(4):
        for b in range(a + 1, 4):
            tot += math.dist(P[3 * v[a]:3 * v[a] + 3], P[3 * v[b]:3 * v[b] + 3])
print(tot / (6 * len(range(0, 5 * m, 35))), max(S))
EOF
)
echo "bench-tet-peer: grid $grid, mean edge $me, values 0..$vmax"
scene="$tmp/tet.scene"
cat > "$scene" <<EOF
image $SIZE $SIZE
eye -0.6 0.5 2.2
center 0 0 0
fov 40
tetmesh $grid
  tf 0 1 1 1 0.02
  tf $(python3 -c "print($vmax*0.3)") 1 0.6 0.2 0.3
  tf $(python3 -c "print($vmax*0.6)") 0.2 0.5 1 0.3
  tf $vmax 1 0 0 0.9
  tf_unit $(python3 -c "print($me*4)")
EOF
csv="$out/tet-vs-vtk.csv"
echo "renderer,setting,threads,seconds,cpu_s,psnr_db,max_abs" > "$csv"
yard="$tmp/yard.png"
"$render" "$scene" -o "$yard" --threads "$THREADS" --preint --step "$(python3 -c "print($me/16)")"
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
mural() {   # name, setting, options...
  local name=$1 setting=$2; shift 2
  local ts=() cs=()
  for i in $(seq "$FRAMES"); do
    "$render" "$scene" -o "$tmp/m.png" --threads "$THREADS" --stats "$tmp/s.json" "$@"
    ts+=("$(python3 -c "import json;print(json.load(open('$tmp/s.json'))['render_s'])")")
    cs+=("$(python3 -c "import json;print(json.load(open('$tmp/s.json'))['first_frame_cpu_s'])")")
  done
  local t; t=$(printf '%s\n' "${ts[@]}" | median)
  local c; c=$(printf '%s\n' "${cs[@]}" | median)
  local d; d=$("$diff" "$tmp/m.png" "$yard" | tail -1)
  local ps; ps=$(echo "$d" | sed -n 's/.*psnr \([^ ]*\).*/\1/p')
  local mx; mx=$(echo "$d" | sed -n 's/.*max_abs \([^ ]*\).*/\1/p')
  echo "$name,$setting,$THREADS,$t,$c,$ps,$mx" | tee -a "$csv"
}
for f in 2 4 8; do mural mural "step=me/$f" --step "$(python3 -c "print($me/$f)")"; done
mural mural-preint "step=0" --preint --step 0
mural mural-preint "step=me/2" --preint --step "$(python3 -c "print($me/2)")"
for mp in zsweep raycast; do
  js=$(xvfb-run -a -s "-screen 0 1280x1280x24" pvpython scripts/vtk-tet-bench.py "$scene" "$mp" "$FRAMES" "$tmp/v.png" | tail -1)
  t=$(echo "$js" | python3 -c "import json,sys;print(json.load(sys.stdin)['median_s'])")
  c=$(echo "$js" | python3 -c "import json,sys;print(json.load(sys.stdin)['cpu_s'])")
  d=$("$diff" "$tmp/v.png" "$yard" | tail -1)
  ps=$(echo "$d" | sed -n 's/.*psnr \([^ ]*\).*/\1/p')
  mx=$(echo "$d" | sed -n 's/.*max_abs \([^ ]*\).*/\1/p')
  echo "vtk-$mp,default,$THREADS,$t,$c,$ps,$mx" | tee -a "$csv"
done
python3 - "$csv" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
mural = [r for r in rows if r['renderer'].startswith('mural')]
for v in [r for r in rows if r['renderer'].startswith('vtk')]:
    ok = [m for m in mural if float(m['psnr_db']) >= float(v['psnr_db'])]
    if not ok:
        print('%s: no Mural point as accurate (%.1f dB)' % (v['renderer'], float(v['psnr_db'])))
        continue
    for col in ('seconds', 'cpu_s'):
        best = min(ok, key=lambda m: float(m[col]))
        print('%s %s %.3f, %.1f dB; fastest Mural at least as accurate: %s %s %.3f, %.1f dB: '
              'ratio %.2f' % (v['renderer'], col, float(v[col]), float(v['psnr_db']),
                              best['renderer'], best['setting'], float(best[col]),
                              float(best['psnr_db']), float(v[col]) / float(best[col])))
EOF
if command -v gnuplot >/dev/null; then
  gnuplot <<EOF
set terminal pngcairo size 800,500
set output "$out/tet-vs-vtk.png"
set datafile separator ","
set xlabel "CPU seconds per frame"
set ylabel "PSNR against the yardstick (dB)"
set logscale x
set key bottom right
plot "< grep '^mural,' $csv" using 5:6 with linespoints title "Mural LSRC sampled", \
     "< grep '^mural-preint,' $csv" using 5:6 with linespoints title "Mural LSRC pre-integrated", \
     "< grep '^vtk-zsweep,' $csv" using 5:6 with points pt 7 ps 1.5 title "VTK ZSweep", \
     "< grep '^vtk-raycast,' $csv" using 5:6 with points pt 5 ps 1.5 title "VTK RayCast"
EOF
fi
