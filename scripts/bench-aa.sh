#!/usr/bin/env bash
# Anti-aliasing as a speed/accuracy knob: renders the built-in `mesh` scene (software
# rasterizer), the built-in `volume` scene and scenes/liver.scene (the liver's label volume,
# ray caster) with mural-render --aa N for N in NS, one thread, and writes doc/bench/aa.csv and the chart doc/bench/aa.png: CPU time per frame
# against PSNR versus the 8 x 8 supersampled frame (doc/antialiasing.md).  Times are also
# printed as ratios to N = 1 of the same run.
#
#   scripts/bench-aa.sh [BUILD]          (BUILD defaults to build; run `make` first)
#   env: SIZE (256), NS ("1 2 3 4 6 8"), REPS (2: the least CPU time of REPS renders)
# About five minutes on a 2-core machine.
set -eu
build=${1:-build}
mr="$build/bin/mural-render"
diff="$build/bin/mural-imgdiff"
[ -x "$mr" ] && [ -x "$diff" ] || { echo "bench-aa: $mr or $diff not built (run make)" >&2; exit 1; }
size=${SIZE:-256}
ns=${NS:-1 2 3 4 6 8}
reps=${REPS:-2}
csv=doc/bench/aa.csv
png=doc/bench/aa.png
mkdir -p doc/bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
field() { sed -n "s/.*\"$2\": \([0-9.e+-]*\).*/\1/p" "$1"; }

echo "renderer,scene,size,aa,samples_per_pixel,cpu_s,render_s,cpu_ratio,psnr_db" > "$csv"
for case in raster:mesh volume:volume volume:scenes/liver.scene; do
  r=${case%%:*} s=${case#*:}
  "$mr" "$s" --renderer "$r" --size "${size}x${size}" --threads 1 --aa 8 -o "$tmp/ref.png" >/dev/null
  base=""
  for n in $ns; do
    best="" bestw=""
    for _ in $(seq "$reps"); do
      "$mr" "$s" --renderer "$r" --size "${size}x${size}" --threads 1 --aa "$n" -o "$tmp/$n.png" \
        --stats "$tmp/$n.json" >/dev/null
      c=$(field "$tmp/$n.json" first_frame_cpu_s) w=$(field "$tmp/$n.json" render_s)
      if [ -z "$best" ] || awk -v a="$c" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$c bestw=$w; fi
    done
    [ -n "$base" ] || base=$best
    if [ "$n" = 8 ]; then p=inf
    else p=$("$diff" "$tmp/$n.png" "$tmp/ref.png" | sed -n 's/.*psnr \([0-9.inf]*\).*/\1/p') || true; fi
    ratio=$(awk -v a="$best" -v b="$base" 'BEGIN { printf "%.2f", a / b }')
    echo "$r,$s,$size,$n,$((n * n)),$best,$bestw,$ratio,$p" >> "$csv"
    printf 'bench-aa: %-6s %-20s --aa %d: %.3f s CPU (%s x of --aa 1), PSNR %s dB vs 8x8\n' \
      "$r" "$s" "$n" "$best" "$ratio" "$p"
  done
done
echo "bench-aa: wrote $csv"

command -v gnuplot >/dev/null || { echo "bench-aa: no gnuplot, chart skipped" >&2; exit 0; }
for s in mesh volume scenes/liver.scene; do
  awk -F, -v s="$s" 'NR > 1 && $2 == s && $9 != "inf" { print $6 * 1000, $9, $4 }' "$csv" > "$tmp/$(basename "$s").dat"
done
gnuplot <<GP
set terminal pngcairo size 900,520 font ",10"
set output '$png'
set title "Supersampling (--aa N, N x N samples, box filter): CPU time per ${size}^2 frame (1 thread)\nagainst PSNR versus the 8 x 8 frame; labels are N"
set grid
set logscale x
set key bottom right
set xlabel 'CPU time per frame (ms, log scale)'
set ylabel 'PSNR vs --aa 8 (dB)'
plot '$tmp/mesh.dat' using 1:2 with linespoints lw 2 pt 7 title 'raster: built-in mesh scene', \
     '' using 1:2:(sprintf("%d", \$3)) with labels offset 0,1 notitle, \
     '$tmp/volume.dat' using 1:2 with linespoints lw 2 pt 5 title 'volume: built-in volume scene (blobs)', \
     '' using 1:2:(sprintf("%d", \$3)) with labels offset 0,1 notitle, \
     '$tmp/liver.scene.dat' using 1:2 with linespoints lw 2 pt 9 title 'volume: scenes/liver.scene (uint8 labels)', \
     '' using 1:2:(sprintf("%d", \$3)) with labels offset 0,1 notitle
GP
echo "bench-aa: wrote $png"
