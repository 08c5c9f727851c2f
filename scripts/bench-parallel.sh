#!/usr/bin/env bash
# Parallel pipeline benchmark (issue 13; a benchmark, not a test).  Writes doc/bench/parallel.csv
# and the gnuplot chart doc/bench/parallel.png.  For two scenes it measures, in one run:
#   one     `mural-render --threads 2 --frames 0:F --discard` (one process, the baseline)
#   sf2     `mural render --mode sort-first --balance adaptive --nodes 2 --threads 1 --discard`
#   sf2dyn  the same with --balance dynamic (the default balancer)
#   sl2     `mural render --mode sort-last  --nodes 2 --threads 1 --discard`
#   sl2ppm / sl2png   sort-last to .ppm and to .png files (output overlapped with rendering)
#   sf8 / sl8         P = 8 nodes x 1 thread: parallel overhead = summed node CPU per frame
#                     over one process's CPU per frame with 1 thread (mural-render --threads 1)
#   pv2 / pv1         ParaView pvbatch: 2 MPI ranks x 1 thread (IceT), 1 rank x 2 threads,
#                     when pvbatch is installed (else the script says so and skips them)
# Scenes: "mesh", an isosurface of the liver labels (build/bench/mural-bench-iso, marching
# tetrahedra at level 80, every 2nd sample in x and y: ~632k triangles) at 1024x1024, made
# here and never committed; "liver", scenes/liver.scene (512x512) on the same labels stored
# raw (ParaView's reader takes no gzip).
# Steady-state frame time: Mural runs, the mean of the stats' wall_s over frames 2..F-1
# (frame-to-frame interval at the launcher); mural-render, its steady_frame_s (frames 1..);
# ParaView, the median Render() time after a warm-up frame.
# Usage: scripts/bench-parallel.sh [--quick] [--rounds R] [--out DIR] [--chart-only]
#   --chart-only  redraw the chart from DIR/parallel.csv
#   --quick     1 round, fewer frames, no ParaView (a smoke run; figures not for the doc)
# The machine is shared: every ratio is within one round; the CSV keeps each round so the
# spread shows.  Frames per run: F = 10 for the mesh, 5 for the liver (its frames take
# seconds).  Bounded: the whole script stops after 40 minutes.  Its daemons listen on
# 127.0.0.1:47410-47411 and are stopped on exit (also on failure or ^C).
set -eu
if [ -z "${BPAR_BOUNDED:-}" ]; then BPAR_BOUNDED=1 exec timeout 2400 "$0" "$@"; fi
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$here/build/bin
bench=$here/build/bench
out=$here/doc/bench
rounds=2 mframes=10 vframes=5 pvframes=5 quick=0 chart_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1; rounds=1; mframes=5; vframes=4; shift;;
    --rounds) rounds=$2; shift 2;;
    --out) out=$2; shift 2;;
    --chart-only) chart_only=1; shift;;
    *) sed -n "2,30p" "$0" >&2; exit 2;;
  esac
done
for t in mural murald mural-node mural-render; do
  [ -x "$bin/$t" ] || { echo "bench-parallel: $bin/$t missing (run make -j2)" >&2; exit 1; }
done
[ -x "$bench/mural-bench-iso" ] || { echo "bench-parallel: $bench/mural-bench-iso missing (make benches)" >&2; exit 1; }
pv=0
if [ "$quick" = 0 ] && command -v pvbatch > /dev/null && command -v mpiexec > /dev/null &&
   command -v xvfb-run > /dev/null; then pv=1
else echo "bench-parallel: pvbatch, mpiexec or xvfb-run not installed (or --quick): no ParaView rows" >&2
fi
peers=${MURAL_PEERS:-$here/../shared/peers}
[ "$pv" = 1 ] && [ ! -f "$peers/pv_scene_bench.py" ] && { echo "bench-parallel: no $peers/pv_scene_bench.py: no ParaView rows" >&2; pv=0; }
mkdir -p "$out"
work=$(mktemp -d /tmp/bpar.XXXXXX)
tris=$(sed -n 's/^triangles=//p' "$out/parallel-mesh.txt" 2>/dev/null || true)
export MURAL_RUN=$work/run
up=0
cleanup() {
  set +e
  [ "$up" = 1 ] && "$here/scripts/local-cluster.sh" down > /dev/null
  rm -rf "$work"
}
trap cleanup EXIT
trap 'echo "bench-parallel: interrupted" >&2; exit 130' INT TERM

if [ "$chart_only" = 0 ]; then
# ---- data: the raw liver labels, the isosurface mesh, both scenes ----
gzip -dc "$here/tests/data/cgal_liver_labels_438x353x165_uint8.raw.gz" > "$work/liver.raw"
sed -e 's/^encoding: gzip/encoding: raw/' -e 's/^data file: .*/data file: liver.raw/' \
  "$here/tests/data/liver.nhdr" > "$work/liver.nhdr"
grep -q '^data file: liver.raw' "$work/liver.nhdr" || echo "data file: liver.raw" >> "$work/liver.nhdr"
"$bench/mural-bench-iso" "$work/liver.nhdr" 80 2,2,1 "$work/iso.ply" > "$work/iso.txt"
tris=$(sed -n 's/.* \([0-9]*\) triangles/\1/p' "$work/iso.txt")
echo "bench-parallel: mesh of $tris triangles" >&2
cat > "$work/mesh.scene" <<EOF
image 1024 1024
background 0 0 0 1
eye 135 -420 160
center 135 109 110
up 0 0 1
fov 40
near 100
far 1200
orbit z 0 360 36
ambient 0.2
light 0 -1 0.5   1 1 1
mesh $work/iso.ply
color 0.85 0.6 0.5
shading gouraud
EOF
sed -e "s|^volume .*|volume $work/liver.nhdr|" "$here/scenes/liver.scene" > "$work/liver.scene"

"$here/scripts/local-cluster.sh" up 2 --base-port 47410 --bin "$bin" > /dev/null; up=1

csv=$work/parallel.csv
echo "round,scene,run,nodes,threads,frames,steady_s,fps,node_cpu_s,one_cpu_s,overhead,vs_one" > "$csv"
# mean of the stats' wall_s over frames 2.. and the mean summed node CPU per frame
stats_mean() {
  python3 - "$1" <<'EOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
rows = sorted(rows, key=lambda d: d["frame"])[2:]
def cpu(d):
    return sum(n.get("cpu_s", n.get("render_cpu_s", 0) + n.get("compose_cpu_s", 0)) for n in d["nodes"])
w = sum(d["wall_s"] for d in rows) / len(rows)
c = sum(cpu(d) for d in rows) / len(rows)
print("%.6f %.6f" % (w, c))
EOF
}
jget() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

for r in $(seq 1 "$rounds"); do
  for sc in mesh liver; do
    s=$work/$sc.scene
    frames=$mframes
    [ "$sc" = liver ] && frames=$vframes
    echo "round $r, $sc" >&2
    timeout 300 "$bin/mural-render" "$s" --threads 2 --frames "0:$frames" --discard --stats "$work/one.json"
    one=$(jget "$work/one.json" steady_frame_s)
    timeout 300 "$bin/mural-render" "$s" --threads 1 --frames "0:$frames" --discard --stats "$work/one1.json"
    one_cpu=$(jget "$work/one1.json" steady_frame_cpu_s)
    one2_cpu=$(jget "$work/one.json" steady_frame_cpu_s)
    echo "$r,$sc,one,1,2,$frames,$one,$(python3 -c "print('%.3f' % (1/$one))"),$one2_cpu,$one_cpu,$(python3 -c "print('%.3f' % ($one2_cpu/$one_cpu))"),1.000" >> "$csv"
    run() {   # name nodes mode output...
      local name=$1 n=$2 mode=$3; shift 3
      timeout 300 "$bin/mural" render "$s" --mode "$mode" --nodes "$n" --threads 1 \
        --frames "0:$frames" --quiet --timeout 120 --stats "$work/$name.jsonl" "$@" 2> "$work/$name.log" ||
        { echo "bench-parallel: $sc $name failed:" >&2; cat "$work/$name.log" >&2; return 1; }
      read -r w c < <(stats_mean "$work/$name.jsonl")
      python3 -c "
w, c, one, oc = $w, $c, $one, $one_cpu
print('$r,$sc,$name,$n,1,$frames,%.6f,%.3f,%.6f,%.6f,%.3f,%.3f' % (w, 1 / w, c, oc, c / oc, w / one))" >> "$csv"
    }
    run sf2 2 sort-first --balance adaptive --discard
    run sf2dyn 2 sort-first --balance dynamic --discard
    run sl2 2 sort-last --discard
    run sl2ppm 2 sort-last -o "$work/frames/%04d.ppm"
    run sl2png 2 sort-last -o "$work/frames/%04d.png"
    rm -rf "$work/frames"
    run sf8 8 sort-first --balance adaptive --discard
    run sl8 8 sort-last --discard
    if [ "$pv" = 1 ]; then
      for cfg in "pv2 2 1" "pv1 1 2"; do
        set -- $cfg
        (cd "$work" && timeout 400 xvfb-run -a -s "-screen 0 1280x1280x24" mpiexec --allow-run-as-root \
           -n "$2" -x LP_NUM_THREADS="$3" pvbatch --symmetric --force-offscreen-rendering \
           "$peers/pv_scene_bench.py" "$s" "$pvframes" "$3" "$work/pv_" > "$work/pv.log" 2>&1) ||
          { echo "bench-parallel: ParaView $1 failed (see below)" >&2; tail -5 "$work/pv.log" >&2; continue; }
        med=$(sed -n 's/^RESULT //p' "$work/pv.log" | python3 -c "import json,sys; print(json.load(sys.stdin)['median_s'])")
        echo "$r,$sc,$1,$2,$3,$pvframes,$med,$(python3 -c "print('%.3f' % (1/$med))"),,,,$(python3 -c "print('%.3f' % ($med/$one))")" >> "$csv"
      done
    fi
  done
done
cp "$csv" "$out/parallel.csv"
echo "triangles=$tris" > "$out/parallel-mesh.txt"
fi
column -s, -t "$out/parallel.csv" >&2

# ---- chart: frames/s over the one-process run's in the same round, per run and scene ----
python3 - "$out/parallel.csv" > "$work/chart.dat" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
runs = ["one", "sf2", "sf2dyn", "sl2", "sl2ppm", "sl2png", "pv2", "pv1"]
label = {"one": "one process\\n2 threads", "sf2": "sort-first\\n2x1 adaptive",
         "sf2dyn": "sort-first\\n2x1 dynamic", "sl2": "sort-last\\n2x1",
         "sl2ppm": "sort-last\\n2x1 .ppm", "sl2png": "sort-last\\n2x1 .png",
         "pv2": "ParaView\\n2 ranks", "pv1": "ParaView\\n1 rank 2 thr"}
runs = [x for x in runs if any(r["run"] == x for r in rows)]
one = {(r["round"], r["scene"]): float(r["fps"]) for r in rows if r["run"] == "one"}
for x in runs:
    vals = []
    for sc in ("mesh", "liver"):
        f = [float(r["fps"]) / one[(r["round"], sc)] for r in rows
             if r["run"] == x and r["scene"] == sc and (r["round"], sc) in one]
        vals += [sum(f) / len(f) if f else 0, min(f) if f else 0, max(f) if f else 0]
    print('"%s" %s' % (label[x], " ".join("%.4f" % v for v in vals)))
EOF
gnuplot <<EOF
set terminal pngcairo size 1100,520 font "sans,10"
set output "$out/parallel.png"
set title "Frames/s relative to one process (mural-render --threads 2) in the same round, 2-core machine\nmesh: $tris-triangle isosurface, 1024x1024; liver: volume, 512x512; bars: min..max over the rounds"
set style data histogram
set style histogram errorbars gap 1 lw 1
set style fill solid 0.7 border -1
set ylabel "frames/s over one process's"
set yrange [0:*]
set bmargin 5
set grid y
set key top right
plot "$work/chart.dat" using 2:3:4:xtic(1) title "mesh", "" using 5:6:7 title "liver", 1 with lines lc rgb "black" dt 2 notitle
EOF
echo "bench-parallel: wrote $out/parallel.csv and $out/parallel.png" >&2
