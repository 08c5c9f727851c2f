#!/usr/bin/env bash
# Sort-last across real daemons: three murald on 127.0.0.1-3, `mural render --mode
# sort-last` with every compositing strategy.  Meshes (P = 2, 3, 5) must be bit-identical to
# mural-render's frames, also where duplicate and coplanar triangles tie in depth (P = 3, 8); the built-in volume at a small size (P = 3, 4) within 1/255, also at
# half and u8 wire precision within their bounds; the same with --compose tree
# --compositors 2 (PVR's pipelined tree on separate compositing tasks), and with --zlib 6
# (compressed pieces: same frames, fewer bytes).  Then a compositing
# task is killed with SIGKILL mid-orbit: the run must fail naming it and leave no process
# behind (a render node killed is recovered from: sl_faults.sh).
. "$(dirname "$0")/vm_common.inc"
for a in 127.0.0.1 127.0.0.2 127.0.0.3; do start_daemon "$a"; done
cat > "$WORK/m.scene" <<'SCENE'
image 120 90
background 0.1 0.1 0.2
eye 0 0.4 3.4
near 0.5
far 10
orbit y 0 40 2
mesh builtin:sphere
  scale 0.5
  translate -0.6 0 0
  color 0.9 0.3 0.2
mesh builtin:torus
  scale 0.45
  translate 0.6 0.1 0
  shading flat
mesh builtin:cube
  scale 0.3
  translate 0 -0.7 0.2
SCENE
cat > "$WORK/v.scene" <<'SCENE'
image 64 48
eye 0.8 0.9 3.6
near 0.1
far 10
orbit y 0 60 2
volume builtin:blobs
  tf 0 0 0 0 0
  tf 0.2 0.9 0.4 0.1 0
  tf 0.4 1 0.5 0.1 0.05
  tf 0.7 1 0.8 0.5 0.3
  tf 1 1 1 1 0.8
  tf_unit 0.02
  shade on
SCENE
# Depth ties (doc/sort-last.md "Operators"): three copies of one cube in other colours, the
# third rotated (coplanar faces, other triangulation): exactly equal depths on and across nodes
cat > "$WORK/t.scene" <<'SCENE'
image 96 72
eye 0.5 0.6 2.6
orbit y -20 40 2
mesh builtin:cube
  scale 0.5
  color 0.9 0.2 0.2
mesh builtin:cube
  scale 0.5
  color 0.2 0.9 0.2
mesh builtin:cube
  scale 0.5
  rotate 90 0 1 0
  color 0.2 0.2 0.9
  shading flat
SCENE
for s in m v t; do
  for f in 0 1; do
    "$BIN/mural-render" "$WORK/$s.scene" --frame $f -o "$WORK/$s-ref$f.png" >/dev/null ||
      fail "mural-render $s frame $f"
  done
done
M() { timeout 120 "$BIN/mural" render "$@" --mode sort-last --hostfile "$WORK/hosts" \
        --secret "$WORK/secret" --quiet; }
check() {   # check SCENE OUTDIR MAXDIFF WHAT
  for f in 0 1; do
    "$BIN/mural-imgdiff" "$2/000$f.png" "$WORK/$1-ref$f.png" --max-diff "$3" >/dev/null ||
      fail "$4: frame $f differs from mural-render by more than $3"
  done
}
for c in direct bswap tree; do
  for p in 2 3 5; do
    out="$WORK/m-$c-$p"
    M "$WORK/m.scene" --nodes $p --compose $c -o "$out/%04d.png" --stats "$out.jsonl" \
      2> "$WORK/log" || { cat "$WORK/log" >&2; fail "mesh $c P=$p: mural render failed"; }
    check m "$out" 0 "mesh $c P=$p"
    [ "$(wc -l < "$out.jsonl")" = 2 ] || fail "mesh $c P=$p: expected 2 stats lines"
  done
  for p in 3 4; do
    out="$WORK/v-$c-$p"
    M "$WORK/v.scene" --nodes $p --compose $c -o "$out/%04d.png" 2> "$WORK/log" ||
      { cat "$WORK/log" >&2; fail "volume $c P=$p: mural render failed"; }
    check v "$out" 1 "volume $c P=$p"
  done
  for q in half u8; do
    out="$WORK/v-$c-$q"
    M "$WORK/v.scene" --nodes 4 --compose $c --precision $q -o "$out/%04d.png" 2> "$WORK/log" ||
      { cat "$WORK/log" >&2; fail "volume $c $q: mural render failed"; }
    check v "$out" 6 "volume $c $q"
  done
  echo "$c: meshes bit-identical (P = 2, 3, 5), volume within 1/255 (P = 3, 4), half and u8 ok"
done
for cp in direct:3 bswap:8; do
  out="$WORK/t-${cp%:*}"
  M "$WORK/t.scene" --nodes "${cp#*:}" --compose "${cp%:*}" -o "$out/%04d.png" 2> "$WORK/log" ||
    { cat "$WORK/log" >&2; fail "ties $cp: mural render failed"; }
  check t "$out" 0 "ties $cp"
done
echo "depth ties: duplicate and coplanar cubes bit-identical to mural-render (direct P = 3, bswap P = 8)"
# --zlib also compresses the pieces between nodes: the same frames, fewer bytes sent by the
# nodes that only composite (every rank but 2, which also sends the frame to the collector)
sent() { grep -o '"rank": [0-9]*[^}]*"bytes_sent": [0-9]*' "$1" |
  awk '{ if ($2 != "2,") s += $NF } END { print s + 0 }'; }
zs=""
for s in m v; do
  out="$WORK/$s-z"
  M "$WORK/$s.scene" --nodes 3 --compose bswap --zlib 6 -o "$out/%04d.png" --stats "$out.jsonl" \
    2> "$WORK/log" || { cat "$WORK/log" >&2; fail "$s --zlib 6: mural render failed"; }
  M "$WORK/$s.scene" --nodes 3 --compose bswap -o "$out-plain/%04d.png" --stats "$out-plain.jsonl" \
    2> "$WORK/log" || { cat "$WORK/log" >&2; fail "$s plain: mural render failed"; }
  [ "$s" = m ] && check m "$out" 0 "mesh --zlib 6" || check v "$out" 1 "volume --zlib 6"
  z=$(sent "$out.jsonl"); n=$(sent "$out-plain.jsonl")
  [ "$z" -gt 0 ] && [ "$z" -lt "$n" ] ||
    fail "$s --zlib 6: nodes sent $z bytes, not fewer than $n without"
  zs="$zs $s $z/$n"
done
echo "--zlib 6: same frames; bytes sent by compositing-only nodes, zlib/plain:$zs"

# the volume speed knobs reach the nodes: without termination and skipping, sort-last
# matches mural-render with the same knobs; `step auto` needs the whole volume and is refused
for f in 0 1; do
  "$BIN/mural-render" "$WORK/v.scene" --frame $f --ert 1 --skip off -o "$WORK/vk-ref$f.png" >/dev/null ||
    fail "mural-render --ert 1 --skip off frame $f"
done
out="$WORK/vk"
M "$WORK/v.scene" --nodes 3 --compose bswap --ert 1 --skip off -o "$out/%04d.png" 2> "$WORK/log" ||
  { cat "$WORK/log" >&2; fail "volume --ert 1 --skip off: mural render failed"; }
check vk "$out" 1 "volume --ert 1 --skip off"
if M "$WORK/v.scene" --nodes 2 --step auto:40 -o "$WORK/va/%04d.png" 2> "$WORK/log"; then
  fail "step auto ran in sort-last"
fi
grep -q "step auto" "$WORK/log" || fail "no message for step auto in sort-last: $(cat "$WORK/log")"
echo "volume knobs: --ert 1 --skip off within 1/255 of mural-render, step auto refused"

# PVR's pipelined tree with separate compositing tasks (--compositors): meshes bit-identical
# (P = 3, K = 1; P = 5, K = 2), the volume within 1/255 (P = 4), 1 and 3 frames in flight
for p in 3 5; do
  out="$WORK/m-pipe-$p"
  M "$WORK/m.scene" --nodes $p --compose tree --compositors 2 --frames-in-flight 3 \
    -o "$out/%04d.png" --stats "$out.jsonl" 2> "$WORK/log" ||
    { cat "$WORK/log" >&2; fail "mesh pipe P=$p C=2: mural render failed"; }
  check m "$out" 0 "mesh pipe P=$p C=2"
  [ "$(grep -o '"role": "compositor"' "$out.jsonl" | wc -l)" = 4 ] ||
    fail "mesh pipe P=$p: expected 2 compositors in each of 2 stats lines"
  grep -q "+ 2 compositors" "$WORK/log" || fail "mesh pipe P=$p: summary does not say the compositors"
done
for d in 1 3; do
  out="$WORK/v-pipe-$d"
  M "$WORK/v.scene" --nodes 4 --compose tree --compositors 2 --frames-in-flight $d \
    -o "$out/%04d.png" 2> "$WORK/log" ||
    { cat "$WORK/log" >&2; fail "volume pipe C=2 depth $d: mural render failed"; }
  check v "$out" 1 "volume pipe C=2 depth $d"
done
# refused before anything starts: compositors with another strategy, or too many
rc=0; M "$WORK/m.scene" --nodes 3 --compose bswap --compositors 1 -o "$WORK/x/%04d.png" 2> "$WORK/log" || rc=$?
[ $rc = 2 ] && grep -q "compose tree" "$WORK/log" || { cat "$WORK/log" >&2; fail "bswap + compositors not refused"; }
rc=0; M "$WORK/m.scene" --nodes 3 --compose tree --compositors 3 -o "$WORK/x/%04d.png" 2> "$WORK/log" || rc=$?
[ $rc = 2 ] && grep -q "at most 2 compositors" "$WORK/log" || { cat "$WORK/log" >&2; fail "3 compositors for P=3 not refused"; }
echo "tree --compositors 2: meshes bit-identical (P = 3, 5), volume within 1/255 (depth 1, 3); bad layouts refused"

# kill -9 of a compositing task mid-orbit (--nodes 4 --compositors 2: ranks 6 and 7)
M "$WORK/v.scene" --nodes 4 --compose tree --compositors 2 --orbit y:0:360:200 --verbose \
  --timeout 60 -o "$WORK/kc/%04d.png" 2> "$WORK/kclog" &
mpid=$!
victim=""
for _ in $(seq 400); do
  victim=$(sed -n 's/.*mural-node: rank \(6\) pid \([0-9]*\) render.*/\1 \2/p' "$WORK/kclog" | head -1)
  [ -n "$victim" ] && [ -f "$WORK/kc/0002.png" ] && break
  sleep 0.05
done
[ -n "$victim" ] || { cat "$WORK/kclog" >&2; fail "no compositor announced itself"; }
set -- $victim
kill -KILL "$2" 2>/dev/null || fail "could not kill compositor pid $2"
if wait $mpid; then cat "$WORK/kclog" >&2; fail "the run succeeded after a compositor was killed"; fi
grep -q "compositor 6 died during frame" "$WORK/kclog" || { cat "$WORK/kclog" >&2; fail "the run did not name compositor 6"; }
echo "kill -9 of compositor 6 (pid $2): run stopped and named it"
no_leftovers /dev/null

# a render node killed mid-orbit is recovered from: tests/integration/sl_faults.sh
echo "sortlast: ok"
