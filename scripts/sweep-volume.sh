#!/usr/bin/env bash
# Speed against accuracy of the volume ray caster: sweeps step size x early-termination
# threshold x empty-space skipping (off, on, on with pre-integration) on builtin:blobs and
# the liver CT (tests/data/liver.nhdr),
# writes doc/volume-sweep.csv and the chart doc/volume-sweep.png (time per frame against PSNR
# versus the reference mode, one line per setting family, one point per step).
#
#   scripts/sweep-volume.sh [BUILD]        (BUILD defaults to build; run `make` first)
#   env: SIZE (256), REPS (2), STEPS ("2,1,0.5,0.25" voxels), ERTS ("1,0.99,0.95,0.9"),
#        REF_STEP (0.0625 voxel: the reference mode's step)
# About 2-3 minutes on a 2-core machine.
set -eu
build=${1:-build}
bench="$build/bench/mural-bench-volume"
[ -x "$bench" ] || { echo "sweep-volume: $bench not built (run make)" >&2; exit 1; }
csv=doc/volume-sweep.csv
png=doc/volume-sweep.png
mkdir -p doc
"$bench" --sweep --data blobs,liver --size "${SIZE:-256}" --reps "${REPS:-2}" \
  --steps "${STEPS:-2,1,0.5,0.25}" --erts "${ERTS:-1,0.99,0.95,0.9}" \
  --ref-step "${REF_STEP:-0.0625}" --csv "$csv"
echo "sweep-volume: wrote $csv"

command -v gnuplot >/dev/null || { echo "sweep-volume: no gnuplot, chart skipped" >&2; exit 0; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# one data file per family: dataset, skipping (2: skipping and pre-integration), threshold
awk -F, -v d="$tmp" 'NR > 1 {
  f = d "/" $1 "_s" ($2 + $11) "_e" $3 ".dat"; print $6, $7, $4 > f }' "$csv"
plot_for() { # dataset -> gnuplot plot clause
  local ds=$1 first=1 clause="" f s e ert lt dt title
  for f in "$tmp/${ds}"_s*_e*.dat; do
    [ -f "$f" ] || continue
    s=$(basename "$f" .dat); e=${s##*_e}; s=${s#*_s}; s=${s%%_e*}
    if [ "$e" = 1 ]; then ert="no ERT"; else ert="ERT $e"; fi
    case "$e" in 1) lt=1;; 0.99) lt=2;; 0.95) lt=3;; *) lt=4;; esac
    case "$s" in
      2) dt=3; title="$ert, skipping, pre-integrated";;
      1) dt=1; title="$ert, skipping";;
      *) dt=2; title="$ert, no skipping";;
    esac
    [ $first = 1 ] || clause="$clause, "
    first=0
    clause="$clause'$f' using 1:2 with linespoints lt $lt dt $dt pt $((6 + s)) lw 1.5 title '$title'"
  done
  echo "$clause"
}
gnuplot <<GP
set terminal pngcairo size 1200,520 font ",10"
set output '$png'
set multiplot layout 1,2 title "Volume ray caster: CPU time per ${SIZE:-256}^2 frame (1 thread) against PSNR vs the reference mode\npoints along a line: step 2, 1, 1/2, 1/4 voxel (left to right)"
set grid
set key below maxrows 2 width -2
set xlabel 'CPU time per frame (ms)'
set ylabel 'PSNR vs reference (dB)'
set title 'builtin:blobs (128^3 float, shaded)'
plot $(plot_for blobs)
set title 'liver CT labels (438x353x165 uint8, shaded)'
plot $(plot_for liver)
unset multiplot
GP
echo "sweep-volume: wrote $png"

# The issue asks the same run to print the rasterizer's throughput against OSMesa's on the same
# mesh at 1024x1024, for a small mesh and a 4-million-triangle one (ratio, triangles/s).
if [ -x "$build/bench/mural-bench-raster" ]; then
  echo "== rasterizer against OSMesa (mural-bench-raster)"
  "$build/bench/mural-bench-raster"
fi
