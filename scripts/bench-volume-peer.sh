#!/usr/bin/env bash
# The volume ray caster against VTK's CPU ray caster (vtkFixedPointVolumeRayCastMapper, run by
# ../shared/peers/vtk_scene_bench.py under pvpython) on exactly the same scenes: same camera,
# orbit, transfer function, image and step, unshaded.  A benchmark, never part of make test.
#
#   scripts/bench-volume-peer.sh [BUILD]          (BUILD defaults to build; run `make all benches` first)
#   env: DATA ("liver blobs phantom"), THREADS ("1 2"), STEPS ("2 1 0.5 0.25" voxels, i.e.
#        times the smallest spacing), SIZE (1024), FRAMES (3 frames of the orbit per point),
#        RENDERERS ("vtk mural mural-preint"; mural-preint is mural-render --preint),
#        PEERS (../shared/peers), OUT (doc/bench), APPEND (1: add rows to an existing CSV),
#        MEASURE (0 with APPEND=1: only the goals and the chart from the existing CSV)
#
# Per data set, thread count and step it times both renderers (median seconds per frame
# over FRAMES frames of the orbit: VTK's wall clock around Render() after a warm-up frame,
# Mural's render_s from mural-render --stats) and measures each against its OWN result at a
# 1/8-voxel step on frame 0 (PSNR over the 8-bit RGB(A) image, mural-imgdiff).  Writes
# OUT/volume-vs-vtk.csv and OUT/volume-vs-vtk.png (time against PSNR, both renderers) and
# prints the speed ratios the issue's goals are stated in:
#   - equal step: VTK time / Mural time at the same step and threads (goal >= 2)
#   - equal accuracy: VTK time at a step / the fastest Mural point (plain or pre-integrated)
#     with a PSNR at least VTK's at that step, same threads (goal >= 3)
# Without pvpython it says so and exits 0.  About 20-40 minutes on a loaded 2-core machine.
set -eu
build=${1:-build}
peers=${PEERS:-../shared/peers}
out=${OUT:-doc/bench}
render="$build/bin/mural-render"
bench="$build/bench/mural-bench-volume"
diff="$build/bin/mural-imgdiff"
for b in "$render" "$bench" "$diff"; do
  [ -x "$b" ] || { echo "bench-volume-peer: $b not built (run make)" >&2; exit 1; }
done
if ! command -v pvpython >/dev/null || ! command -v xvfb-run >/dev/null; then
  echo "bench-volume-peer: pvpython or xvfb-run not installed" \
       "(apt-get install -y paraview python3-paraview xvfb); nothing measured"
  exit 0
fi
[ -f "$peers/vtk_scene_bench.py" ] || { echo "bench-volume-peer: no $peers/vtk_scene_bench.py" >&2; exit 1; }
DATA=${DATA:-liver blobs phantom}
THREADS=${THREADS:-1 2}
STEPS=${STEPS:-2 1 0.5 0.25}
SIZE=${SIZE:-1024}
FRAMES=${FRAMES:-3}
RENDERERS=${RENDERERS:-vtk mural mural-preint}
mkdir -p "$out"
csv="$out/volume-vs-vtk.csv"
png="$out/volume-vs-vtk.png"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# ---- the volumes, as detached raw uint8 NRRD with the first sample at the world origin
gunzip -c tests/data/cgal_liver_labels_438x353x165_uint8.raw.gz > "$tmp/liver.raw"
sed -e 's/^encoding: gzip/encoding: raw/' -e 's/^data file: .*/data file: liver.raw/' \
  tests/data/liver.nhdr > "$tmp/liver.nhdr"
"$bench" --export blobs8 "$tmp/blobs.nhdr"
"$bench" --export phantom "$tmp/phantom.nhdr"

# smallest spacing per data set (world units per voxel)
minsp() { case $1 in liver) echo 0.617188;; blobs) echo 0.015748031496062992;; phantom) echo 0.0078431372549019607;; esac; }

# scene_for DATA STEP_WORLD > scene file (unshaded: VTK's script renders unshaded)
scene_for() {
  echo "image $SIZE $SIZE"
  echo "background 0 0 0 1"
  case $1 in
  liver)
    printf '%s\n' "eye 135 -420 160" "center 135 109 110" "up 0 0 1" "fov 40" "near 100" \
      "far 1200" "orbit z 0 360 24" "volume liver.nhdr"
    grep '^tf ' scenes/liver.scene
    echo "tf_unit 1";;
  blobs)   # builtin:blobs8 moved to [0,2]^3; the camera of mural-bench-volume
    printf '%s\n' "eye 2.6 2.1 3.6" "center 1 1 1" "up 0 1 0" "fov 40" "near 0.1" "far 20" \
      "orbit y 0 360 24" "volume blobs.nhdr" "tf 0 0 0 0 0" "tf 51 0.1 0.2 0.9 0" \
      "tf 89.25 0.2 0.5 1 0.05" "tf 153 1 0.6 0.1 0.15" "tf 255 1 1 1 0.6" "tf_unit 0.02";;
  phantom) # builtin:phantom moved to [0,2]^3, genvol_default_tf("phantom")
    printf '%s\n' "eye 3.6 -2.2 2.3" "center 1 1 1" "up 0 0 1" "fov 40" "near 0.1" "far 20" \
      "orbit z 0 360 24" "volume phantom.nhdr" "tf 0 0 0 0 0" "tf 30 0 0 0 0" \
      "tf 45 0.9 0.6 0.5 0.003" "tf 58 0.9 0.7 0.6 0.006" "tf 66 0 0 0 0" "tf 70 1 0.5 0.2 0.3" \
      "tf 84 1 0.8 0.3 0.4" "tf 95 0 0 0 0" "tf 110 0 0 0 0" "tf 255 1 1 0.95 0.05" \
      "tf_unit 0.02";;
  esac
  echo "step $2"
  echo "shade off"
}

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
psnr_of() { "$diff" "$1" "$2" --max-diff 255 | awk '{ for (i = 1; i < NF; i++) if ($i == "psnr") print $(i + 1) }'; }

# mural DATA STEP THREADS FRAMES DIR [OPTIONS] -> "median min" of render_s; frames in
# DIR/NNNN.png
mural() {
  local sc="$tmp/$1-$2.scene" f times="" dir=$5
  scene_for "$1" "$2" > "$sc"
  mkdir -p "$dir"
  shift 5
  for ((f = 0; f < FRAMES_NOW; f++)); do
    "$render" "$sc" -o "$dir/$(printf %04d $f).png" --frame $f --threads "$THREADS_NOW" \
      --stats "$dir/s.json" "$@" >/dev/null 2>&1
    times="$times $(sed -n 's/.*"render_s": \([0-9.e+-]*\).*/\1/p' "$dir/s.json")"
  done
  echo "$(echo $times | tr ' ' '\n' | median) $(echo $times | tr ' ' '\n' | sort -g | head -1)"
}
# vtk DATA STEP THREADS FRAMES DIR -> "median min" seconds; frames in DIR/vtk_NNNN.png
vtk() {
  local sc="$tmp/$1-$2.scene"
  scene_for "$1" "$2" > "$sc"
  xvfb-run -a -s "-screen 0 $((SIZE + 256))x$((SIZE + 256))x24" \
    pvpython "$peers/vtk_scene_bench.py" "$sc" "$3" "$4" "$5" 2>/dev/null |
    sed -n 's/.*"median_s": \([0-9.e+-]*\), "min_s": \([0-9.e+-]*\).*/\1 \2/p'
}
# run RENDERER DATA STEP THREADS FRAMES DIR -> "median min"; first frame: frame0 RENDERER DIR
run() {
  local r=$1
  shift
  THREADS_NOW=$3 FRAMES_NOW=$4
  case $r in
    vtk) vtk "$@";;
    mural) mural "$@";;
    mural-preint) mural "$@" --preint;;
  esac
}
frame0() { [ "$1" = vtk ] && echo "$2/vtk_0000.png" || echo "$2/0000.png"; }

[ "${APPEND:-0}" = 1 ] && [ -f "$csv" ] ||
  echo "dataset,renderer,threads,step_vox,step,median_s,psnr_db,min_s" > "$csv"
[ "${MEASURE:-1}" = 1 ] || DATA_RUN=""
for d in ${DATA_RUN-$DATA}; do
  sp=$(minsp "$d")
  ref8=$(awk -v s="$sp" 'BEGIN { printf "%.9g", s / 8 }')
  echo "== $d: references at 1/8 voxel (each renderer's own), frame 0"
  for r in $RENDERERS; do run "$r" "$d" "$ref8" 2 1 "$tmp/$d-$r-ref" >/dev/null; done
  for t in $THREADS; do
    for s in $STEPS; do
      st=$(awk -v s="$sp" -v k="$s" 'BEGIN { printf "%.9g", s * k }')
      line=$(printf '%-8s %d thr step %-5s' "$d" "$t" "$s")
      for r in $RENDERERS; do
        read -r tr trmin <<< "$(run "$r" "$d" "$st" "$t" "$FRAMES" "$tmp/o")"
        pr=$(psnr_of "$(frame0 "$r" "$tmp/o")" "$(frame0 "$r" "$tmp/$d-$r-ref")")
        echo "$d,$r,$t,$s,$st,$tr,$pr,$trmin" >> "$csv"
        line="$line  $r $(printf '%.3f s %.1f dB' "$tr" "$pr")"
        rm -rf "$tmp/o"
      done
      echo "$line"
    done
  done
done
echo "bench-volume-peer: wrote $csv"

echo "== goals (ratios of VTK's median time to Mural's, same run; min-of-frames ratio in brackets)"
awk -F, 'NR > 1 { k = $1 "," $3; t[$1 "," $2 "," $3 "," $4] = $6; p[$1 "," $2 "," $3 "," $4] = $7; tn[$1 "," $2 "," $3 "," $4] = $8;
                 key[k] = 1; if ($2 ~ /^mural/) { n[k]++; mt[k, n[k]] = $6; mp[k, n[k]] = $7 } }
  END {
    for (k in key) {
      split(k, a, ",")
      for (q in t) {
        split(q, b, ",")
        if (b[1] != a[1] || b[3] != a[2] || b[2] != "vtk") continue
        m = a[1] ",mural," a[2] "," b[4]
        eq = t[q] / t[m]
        best = -1
        for (i = 1; i <= n[k]; i++) if (mp[k, i] + 0 >= p[q] + 0 && (best < 0 || mt[k, i] < best)) best = mt[k, i]
        ok = (eq >= 2) ? "ok  " : "MISS"
        ok = ok sprintf(" [%.2fx]", tn[q] / tn[m])
        acc = "no Mural point as accurate"
        if (best > 0) acc = sprintf("%5.2fx (goal 3) %s", t[q] / best, (t[q] / best >= 3) ? "ok" : "MISS")
        printf "%-8s %s thr step %-5s equal step %5.2fx (goal 2) %s   equal accuracy %s\n", a[1], a[2], b[4], eq, ok, acc
      }
    }
  }' "$csv" | sort

command -v gnuplot >/dev/null || { echo "bench-volume-peer: no gnuplot, chart skipped" >&2; exit 0; }
plots=""
for d in $DATA; do
  for r in mural mural-preint vtk; do
    for t in $THREADS; do
      awk -F, -v d="$d" -v r="$r" -v t="$t" '$1 == d && $2 == r && $3 == t { print $6, $7, $4 }' "$csv" > "$tmp/$d-$r-$t.dat"
    done
  done
done
panel() {
  local d=$1 c="" r t lt
  for r in mural mural-preint vtk; do
    for t in $THREADS; do
      [ -s "$tmp/$d-$r-$t.dat" ] || continue
      case $r in mural) lt=1;; vtk) lt=2;; *) lt=3;; esac
      [ -n "$c" ] && c="$c, "
      c="$c'$tmp/$d-$r-$t.dat' using 1:2 with linespoints lt $lt dt $t pt $((4 + t)) lw 1.5 title '$r, $t thread(s)'"
    done
  done
  echo "$c"
}
{
  echo "set terminal pngcairo size 1500,520 font ',10'"
  echo "set output '$png'"
  echo "set multiplot layout 1,$(echo $DATA | wc -w) title \"Mural's volume caster against VTK's vtkFixedPointVolumeRayCastMapper, ${SIZE}^2, unshaded, median of $FRAMES orbit frames\\npoints along a line: step $STEPS voxel; PSNR of each against its own 1/8-voxel image\""
  echo "set grid"
  echo "set logscale x"
  echo "set key top left"
  echo "set xlabel 'seconds per frame (log)'"
  echo "set ylabel 'PSNR (dB)'"
  for d in $DATA; do
    echo "set title '$d'"
    echo "plot $(panel "$d")"
  done
  echo "unset multiplot"
} | gnuplot
echo "bench-volume-peer: wrote $png"
