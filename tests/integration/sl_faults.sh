#!/usr/bin/env bash
# Sort-last faults across real daemons (issue 11, doc/stability.md): three murald on
# 127.0.0.1-3, 4 render nodes, a 40-frame orbit.  A render node's task is killed with
# SIGKILL mid-run: the run must go on over the survivors (re-partitioned), exit 0 and write
# every frame, meshes bit-identical and volumes within 1/255 of mural-render; nothing may be
# left running.  The collector killed: the master collects the frames itself.  The same when a daemon's session handler is SIGKILLed and when a daemon is
# stopped with SIGTERM (its hosts' nodes lost), and when a node is SIGSTOPped (taken for lost
# after a deadline from the measured frame times, SIGCONTed at the end).
. "$(dirname "$0")/vm_common.inc"
for a in 127.0.0.1 127.0.0.2 127.0.0.3; do start_daemon "$a"; done
NF=40
cat > "$WORK/m.scene" <<SCENE
image 96 72
background 0.1 0.1 0.2
eye 0 0.4 3.4
near 0.5
far 10
orbit y 0 360 $NF
mesh builtin:sphere
  scale 0.5
  translate -0.6 0 0
  color 0.9 0.3 0.2
mesh builtin:torus
  scale 0.45
  translate 0.6 0.1 0
  shading flat
SCENE
cat > "$WORK/v.scene" <<SCENE
image 64 48
eye 0.8 0.9 3.6
near 0.1
far 10
orbit y 0 360 $NF
volume builtin:blobs
  tf 0 0 0 0 0
  tf 0.2 0.9 0.4 0.1 0
  tf 0.4 1 0.5 0.1 0.05
  tf 0.7 1 0.8 0.5 0.3
  tf 1 1 1 1 0.8
  tf_unit 0.02
  shade on
SCENE
for s in m v; do
  mkdir -p "$WORK/$s-ref"
  "$BIN/mural-render" "$WORK/$s.scene" --frames 0:$NF -o "$WORK/$s-ref/%04d.png" >/dev/null ||
    fail "mural-render $s"
done
M() { timeout 120 "$BIN/mural" render "$@" --mode sort-last --hostfile "$WORK/hosts" \
        --secret "$WORK/secret" --verbose --timeout 60; }
# all_frames SCENE OUTDIR MAXDIFF WHAT: every frame written and within MAXDIFF of mural-render
all_frames() {
  local f n
  n=$(ls "$2" | wc -l)
  [ "$n" = $NF ] || fail "$4: $n of $NF frames written"
  for f in $(seq 0 $((NF - 1))); do
    "$BIN/mural-imgdiff" "$2/$(printf %04d "$f").png" "$WORK/$1-ref/$(printf %04d "$f").png" \
      --max-diff "$3" >/dev/null || fail "$4: frame $f differs from mural-render by more than $3"
  done
}
# victim LOG RANKS OUTDIR: waits until a task of a rank matching RANKS announced itself and
# frame 3 is written; prints "rank pid"
victim() {
  local v=""
  for _ in $(seq 600); do
    v=$(sed -n "s/.*mural-node: rank \($2\) pid \([0-9]*\) render.*/\1 \2/p" "$1" | head -1)
    [ -n "$v" ] && [ -f "$3/0003.png" ] && break
    sleep 0.05
  done
  [ -n "$v" ] || { cat "$1" >&2; fail "no task of rank $2 announced itself"; }
  echo "$v"
}

# kill -9 of a render node mid-orbit: the run goes on over the survivors
for s in m v; do
  out="$WORK/k$s"
  M "$WORK/$s.scene" --nodes 4 --compose bswap -o "$out/%04d.png" 2> "$WORK/klog$s" &
  mpid=$!
  set -- $(victim "$WORK/klog$s" '[3-5]' "$out")
  kill -KILL "$2" 2>/dev/null || fail "could not kill node pid $2"
  wait $mpid || { cat "$WORK/klog$s" >&2; fail "$s: the run failed after node $1 was killed"; }
  grep -q "node $1 died during frame [0-9]*; its share re-partitioned over 3 nodes" "$WORK/klog$s" ||
    { cat "$WORK/klog$s" >&2; fail "$s: the loss of node $1 was not reported"; }
  [ $s = m ] && all_frames m "$out" 0 "mesh, node $1 killed" || all_frames v "$out" 1 "volume, node $1 killed"
  echo "$s: kill -9 of node $1 (pid $2): $(grep -o 'died during frame [0-9]*' "$WORK/klog$s"), all $NF frames right"
  no_leftovers /dev/null
done

# kill -9 of the collector: the master collects the frames itself, the rest redone
out="$WORK/kc"
M "$WORK/m.scene" --nodes 3 --compose tree -o "$out/%04d.png" 2> "$WORK/kclog" &
mpid=$!
v=""
for _ in $(seq 600); do
  v=$(sed -n 's/.*mural-node: rank 1 pid \([0-9]*\) collector.*/\1/p' "$WORK/kclog" | head -1)
  [ -n "$v" ] && [ -f "$out/0003.png" ] && break
  sleep 0.05
done
[ -n "$v" ] || { cat "$WORK/kclog" >&2; fail "the collector did not announce itself"; }
kill -KILL "$v" 2>/dev/null || fail "could not kill the collector (pid $v)"
wait $mpid || { cat "$WORK/kclog" >&2; fail "the run failed after the collector was killed"; }
grep -q "the collector (rank 1) died; the master collects the frames itself" "$WORK/kclog" ||
  { cat "$WORK/kclog" >&2; fail "the collector's loss was not reported"; }
all_frames m "$out" 0 "mesh, collector killed"
echo "kill -9 of the collector (pid $v): the master collected the rest, all $NF frames bit-identical"
no_leftovers /dev/null

# SIGSTOP of a render node (hung, not dead): after a deadline from the measured frame times
# (10 x the median, at least 2 s) it is pinged, does not answer and is taken for lost; the run
# finishes on the others long before the 20 s the node stays stopped
out="$WORK/stop"
M "$WORK/v.scene" --nodes 4 --compose tree -o "$out/%04d.png" 2> "$WORK/slog" &
mpid=$!
set -- $(victim "$WORK/slog" '[2-5]' "$out")
kill -STOP "$2"
t0=$(date +%s.%N)
wait $mpid || { kill -CONT "$2"; cat "$WORK/slog" >&2; fail "SIGSTOP: the run failed"; }
t=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
kill -CONT "$2" 2>/dev/null || true
grep -q "node $1 did not answer within" "$WORK/slog" || { cat "$WORK/slog" >&2; fail "SIGSTOP: node $1 not taken for lost"; }
all_frames v "$out" 1 "volume, node $1 stopped"
awk -v t="$t" 'BEGIN { exit !(t < 20) }' || fail "SIGSTOP: the run took $t s after the stop"
echo "SIGSTOP of node $1: $(grep -o 'did not answer within [0-9.]* s' "$WORK/slog"), run done $t s after the stop, all $NF frames right"
no_leftovers /dev/null

# the session handler of the third daemon (murald's forked child serving this session)
# killed, then the second daemon stopped with SIGTERM (its tasks die): both hosts' render
# nodes are lost, the run goes on over the others.  The collector (rank 1) is on the first
# host (tid 0x10001), which stays.
# wait_frame OUTDIR: until frame 3 is written
wait_frame() { for _ in $(seq 600); do [ -f "$1/0003.png" ] && return 0; sleep 0.05; done; fail "no frame 3 in $1"; }
for what in handler sigterm; do
  out="$WORK/h$what"
  M "$WORK/v.scene" --nodes 4 --compose direct -o "$out/%04d.png" 2> "$WORK/hlog$what" &
  mpid=$!
  wait_frame "$out"
  grep -q '^\[t65537\] mural-node: rank 1 pid [0-9]* collector' "$WORK/hlog$what" ||
    { cat "$WORK/hlog$what" >&2; fail "$what: the collector is not on the first host"; }
  if [ $what = handler ]; then
    d=${DPIDS[2]}; h=$(ps -o pid= --ppid "$d" | head -1)
    [ -n "$h" ] || fail "no session handler under murald $d"
    kill -KILL $h
  else
    kill -TERM "${DPIDS[1]}"
  fi
  wait $mpid || { cat "$WORK/hlog$what" >&2; fail "$what: the run failed"; }
  grep -q "re-partitioned over" "$WORK/hlog$what" ||
    { cat "$WORK/hlog$what" >&2; fail "$what: no re-partition reported"; }
  all_frames v "$out" 1 "volume, $what"
  echo "$what: $(grep -c 're-partitioned over' "$WORK/hlog$what") node(s) lost, all $NF frames within 1/255"
  no_leftovers /dev/null
done
echo "sl_faults: ok"
