#!/usr/bin/env bash
# Benchmark (not a test): the time from a camera change to the new frame in a `mural session`
# against a fresh `mural render` of the same frame (spawn, load, render, write), for the liver
# volume (tests/data) and a 632k-triangle isosurface mesh of it (mural-bench-iso, marching
# tetrahedra at step 2,2,1), P = 2 and 4 render nodes, on daemons of its own on 127.0.0.1.
# Session: after a first render (the load), REPS camera changes, each followed by `render
# frame` with the frame written as PNG; the figure is the render's time as the session's
# answer reports it (task messages, render, collect, write).  Fresh: the wall time of `mural
# render` of the same scene and camera, REPS times.  Both medians; the ratio fresh/session
# (goal: >= 5).  Also: a transfer-function change on the liver (the nodes' bytes read from
# disk before and after it).  Output: a table on stdout, CSV in $OUT (default
# build/bench-session.csv).  Needs `make benches`.  Knobs: REPS (5), PS ("2 4"), IMAGE (512).
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-$here/build}
bin=$BUILD/bin
bench=$BUILD/bench
REPS=${REPS:-5}
PS=${PS:-"2 4"}
IMAGE=${IMAGE:-512}
OUT=${OUT:-$BUILD/bench-session.csv}
[ -x "$bench/mural-bench-iso" ] || { echo "bench-session: $bench/mural-bench-iso missing (make benches)" >&2; exit 1; }
work=$(mktemp -d /tmp/mural-bench-session.XXXXXX)
chmod 700 "$work"
export MURAL_RUN=$work/run
mkdir -m 700 "$MURAL_RUN"
dpids=()
cleanup() {
  for p in "${dpids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  sleep 0.3
  for p in "${dpids[@]}"; do kill -KILL -- "-$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
(umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$work/secret")
mkdir "$work/progs"
cp "$BUILD/libexec/mural/mural-node" "$work/progs/"
port=$((30000 + ($$ * 11) % 20000))
for a in 127.0.0.1 127.0.0.2; do
  setsid "$bin/murald" --foreground --bind "$a" --port "$port" --secret "$work/secret" \
    --programs "$work/progs" --log "$work/murald-$port.log" &
  dpids+=($!)
  echo "$a:$port slots=2" >> "$work/hosts"
  port=$((port + 1))
done
sleep 0.5
H=(--hostfile "$work/hosts" --secret "$work/secret")

# data
gzip -dc "$here/tests/data/cgal_liver_labels_438x353x165_uint8.raw.gz" > "$work/liver.raw"
sed -e 's/^encoding: gzip/encoding: raw/' -e 's/^data file: .*/data file: liver.raw/' \
  "$here/tests/data/liver.nhdr" > "$work/liver.nhdr"
"$bench/mural-bench-iso" "$work/liver.nhdr" 80 2,2,1 "$work/iso.ply" > "$work/iso.txt"
tris=$(sed -n 's/.* \([0-9]*\) triangles/\1/p' "$work/iso.txt")
cam='eye 135 -420 160
center 135 109 110
up 0 0 1
fov 40
near 100
far 1200'
sed -e "s#\.\./tests/data/liver.nhdr#$here/tests/data/liver.nhdr#" -e "s/^image .*/image $IMAGE $IMAGE/" \
  "$here/scenes/liver.scene" > "$work/volume.scene"
printf 'image %s %s\n%s\nambient 0.2\nlight 0 -1 0.5 1 1 1\nmesh %s\n  color 0.8 0.5 0.4\n' \
  "$IMAGE" "$IMAGE" "$cam" "$work/iso.ply" > "$work/mesh.scene"

median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
eye() { awk -v k="$1" 'BEGIN {a = k * 0.2; printf "%.4f %.4f 160", 135 + 529 * sin(a), 109 - 529 * cos(a)}'; }

echo "scene,triangles,P,session_s,fresh_s,ratio" > "$OUT"
printf '%-7s %9s %2s %11s %10s %7s\n' scene triangles P session_s fresh_s ratio
for sc in volume mesh; do
  for P in $PS; do
    # the session: one load, then REPS camera changes, each with its frame
    {
      echo "set -nodes $P"; echo open; echo "load $work/$sc.scene"
      echo "output -o $work/s-$sc-$P-%02d.png"; echo "render frame"
      for k in $(seq "$REPS"); do echo "camera eye $(eye "$k")"; echo "render frame"; done
      echo stats; echo quit
    } > "$work/script"
    timeout 600 "$bin/mural" session "$work/script" --name bench "${H[@]}" > "$work/ans" 2> "$work/err" ||
      { cat "$work/err" >&2; echo "bench-session: the session failed" >&2; exit 1; }
    grep -q '^error' "$work/ans" && { cat "$work/ans" >&2; exit 1; }
    s=$(grep '^ok render' "$work/ans" | tail -n "$REPS" | sed 's/.* in \([0-9.]*\) s .*/\1/' | median)
    # fresh runs of the same frames
    for k in $(seq "$REPS"); do
      { cat "$work/$sc.scene"; echo "eye $(eye "$k")"; echo "orbit y 0 0 1"; } > "$work/f.scene"
      t0=$(date +%s.%N)
      timeout 600 "$bin/mural" render "$work/f.scene" --nodes "$P" -o "$work/f-%02d.png" --quiet "${H[@]}" 2> /dev/null
      t1=$(date +%s.%N)
      echo "$t1 - $t0" | bc
      # the session's last frame (camera REPS) is the same as mural render's (meshes: exactly)
      [ "$k" != "$REPS" ] || [ "$sc" = volume ] || cmp -s "$work/f-00.png" "$work/s-$sc-$P-00.png" ||
        { echo "bench-session: session frame differs from mural render's" >&2; exit 1; }
    done > "$work/fresh"
    f=$(median < "$work/fresh")
    r=$(echo "scale=2; $f / $s" | bc)
    n=$([ "$sc" = mesh ] && echo "$tris" || echo 0)
    printf '%-7s %9s %2s %11.4f %10.4f %7s\n' "$sc" "$n" "$P" "$s" "$f" "$r"
    echo "$sc,$n,$P,$s,$f,$r" >> "$OUT"
  done
done

# a transfer-function change on the liver: what the nodes read from disk
{
  echo "set -nodes 2"; echo open; echo "load $work/volume.scene"; echo "output none"
  echo "render frame"; echo stats
  echo "tf 0 0 0 0 0 0 80 0 0 0 0 84 1 0.3 0.2 0.2 127 0.3 0.45 0.95 0.8 255 1 1 1 1"
  echo "render frame"; echo stats; echo quit
} > "$work/script"
timeout 600 "$bin/mural" session "$work/script" --name bench "${H[@]}" > "$work/ans" 2>/dev/null
echo "tf change on the liver (P=2):"
grep '^ok render' "$work/ans" | sed 's/^/  /'
grep '^ok stats' "$work/ans" | grep -o 't[0-9]* node read [0-9]* B' | sed 's/^/  /'
