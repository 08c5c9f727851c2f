#!/usr/bin/env bash
# Sort-first across real daemons: three murald on 127.0.0.1-3, `mural render` with P = 1, 2,
# 3, 4 and 7 render nodes and every balancer; every frame must be bit-identical to
# mural-render's.  Then a render node is killed with SIGKILL mid-orbit: the run must still
# write every frame bit-identical, say the node died, and leave no process behind; killing
# the collector, or every render node, fails the run with a message, and the frames written
# before are bit-identical.
. "$(dirname "$0")/vm_common.inc"
for a in 127.0.0.1 127.0.0.2 127.0.0.3; do start_daemon "$a"; done
cat > "$WORK/s.scene" <<'SCENE'
image 160 120
background 0.1 0.1 0.2
eye 0 0.4 3.4
near 0.5
far 10
orbit y 0 40 3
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
for f in 0 1 2; do
  "$BIN/mural-render" "$WORK/s.scene" --frame $f -o "$WORK/ref$f.png" >/dev/null || fail "mural-render frame $f"
done
M() { timeout 120 "$BIN/mural" render "$@" --hostfile "$WORK/hosts" --secret "$WORK/secret" --quiet; }
for p in 1 2 3 4 7; do
  for b in static dynamic adaptive reactive; do
    out="$WORK/p$p-$b"
    M "$WORK/s.scene" --nodes $p --balance $b -o "$out/%04d.png" --stats "$out.jsonl" \
      2> "$WORK/log" || { cat "$WORK/log" >&2; fail "P=$p $b: mural render failed"; }
    for f in 0 1 2; do
      "$BIN/mural-imgdiff" "$out/000$f.png" "$WORK/ref$f.png" >/dev/null ||
        fail "P=$p $b: frame $f differs from mural-render"
    done
    [ "$(wc -l < "$out.jsonl")" = 3 ] || fail "P=$p $b: expected 3 stats lines"
  done
  echo "P=$p: all balancers bit-identical"
done

# one host of the hostfile down at the start: the run goes on the hosts that are up and names
# the missing one; --min-nodes more than the live slots refuses with exit 3
dead=$((PORT_BASE + 60))
cp "$WORK/hosts" "$WORK/hosts-down"; echo "127.0.0.4:$dead slots=3" >> "$WORK/hosts-down"
timeout 120 "$BIN/mural" render "$WORK/s.scene" --hostfile "$WORK/hosts-down" --secret "$WORK/secret" \
  --balance dynamic -o "$WORK/down/%04d.png" 2> "$WORK/log" || { cat "$WORK/log" >&2; fail "run with a host down failed"; }
grep -q "127.0.0.4:$dead is down" "$WORK/log" || { cat "$WORK/log" >&2; fail "the down host was not named"; }
grep -q "on 9 nodes" "$WORK/log" || { cat "$WORK/log" >&2; fail "expected the 9 live slots as nodes"; }
for f in 0 1 2; do
  "$BIN/mural-imgdiff" "$WORK/down/000$f.png" "$WORK/ref$f.png" >/dev/null || fail "host down: frame $f differs"
done
rc=0
timeout 60 "$BIN/mural" render "$WORK/s.scene" --hostfile "$WORK/hosts-down" --secret "$WORK/secret" \
  --min-nodes 10 --quiet -o "$WORK/down2/%04d.png" 2> "$WORK/log" || rc=$?
[ "$rc" = 3 ] || { cat "$WORK/log" >&2; fail "--min-nodes 10 with 9 live slots: exit $rc, expected 3"; }
grep -q "offer 9 slots, --min-nodes asks for 10" "$WORK/log" || { cat "$WORK/log" >&2; fail "--min-nodes message"; }
echo "one host down at start: ran on the live hosts, bit-identical; --min-nodes refused"

# kill -9 of a render node mid-orbit (120 frames: a quiet machine renders 10 in 0.15 s, which
# could end the run before the kill lands)
cat > "$WORK/k.scene" <<'SCENE'
image 200 150
eye 0 0.3 3.2
near 0.5
far 10
orbit y 0 120 120
mesh builtin:sphere
  scale 0.6
mesh builtin:torus
  scale 0.4
  translate 0.5 0.4 0.3
SCENE
M "$WORK/k.scene" --nodes 4 --balance dynamic --verbose --timeout 60 -o "$WORK/k/%04d.png" \
  2> "$WORK/klog" &
mpid=$!
victim=""
for _ in $(seq 200); do
  victim=$(sed -n 's/.*mural-node: rank [2-9] pid \([0-9]*\) render.*/\1/p' "$WORK/klog" | head -1)
  [ -n "$victim" ] && [ -f "$WORK/k/0001.png" ] && break
  sleep 0.05
done
[ -n "$victim" ] || { cat "$WORK/klog" >&2; fail "no render node announced itself"; }
kill -KILL "$victim" 2>/dev/null || fail "could not kill node pid $victim"
wait $mpid || { cat "$WORK/klog" >&2; fail "the run failed after a node was killed"; }
grep -q "died" "$WORK/klog" || { cat "$WORK/klog" >&2; fail "the run did not report the dead node"; }
"$BIN/mural-render" "$WORK/k.scene" --frames 0:120 -o "$WORK/kref/%04d.png" >/dev/null 2>&1 ||
  fail "mural-render of the orbit failed"
for f in $(seq 0 119); do
  n=$(printf %04d $f)
  "$BIN/mural-imgdiff" "$WORK/k/$n.png" "$WORK/kref/$n.png" >/dev/null ||
    fail "after the kill: frame $f differs"
done
echo "kill -9 of node pid $victim mid-orbit: 120 frames bit-identical"
no_leftovers /dev/null

# kill -9 of the collector, then of every render node, mid-orbit (doc/sort-first.md "When a
# node dies"): the run fails (exit 1) saying why, and every frame it wrote is bit-identical
sed 's/^orbit y 0 120 120$/orbit y 0 120 60/' "$WORK/k.scene" > "$WORK/k60.scene"   # long: the kill lands mid-run
killrun() {   # killrun WHAT RANKPATTERN COUNT MESSAGE: a 3-node run, SIGKILL the ranks matching
  local what=$1 pat=$2 log="$WORK/log-$1" out="$WORK/o-$1" pids="" rc=0
  M "$WORK/k60.scene" --nodes 3 --balance dynamic --verbose --timeout 60 -o "$out/%04d.png" \
    2> "$log" &
  local mp=$!
  for _ in $(seq 200); do
    pids=$(sed -n "s/.*mural-node: rank $pat pid \([0-9]*\) .*/\1/p" "$log" | tr '\n' ' ')
    [ "$(echo $pids | wc -w)" -ge "$3" ] && [ -f "$out/0001.png" ] && break
    sleep 0.05
  done
  [ "$(echo $pids | wc -w)" -ge "$3" ] || { cat "$log" >&2; fail "$what: ranks did not announce themselves"; }
  kill -KILL $pids 2>/dev/null || fail "$what: could not kill $pids"
  wait $mp || rc=$?
  [ $rc = 1 ] || { cat "$log" >&2; fail "$what: mural exited $rc, want 1"; }
  grep -q "$4" "$log" || { cat "$log" >&2; fail "$what: no '$4' in the error"; }
  local n=0
  for f in "$out"/*.png; do
    local k; k=$(basename "$f" .png); k=$((10#$k))
    "$BIN/mural-render" "$WORK/k60.scene" --frame $k -o "$WORK/kref.png" >/dev/null
    "$BIN/mural-imgdiff" "$f" "$WORK/kref.png" >/dev/null || fail "$what: written frame $k differs"
    n=$((n + 1))
  done
  [ $n -lt 60 ] || fail "$what: all 60 frames written although the run failed"
  echo "kill -9 of the $what mid-orbit: exit 1 ('$4'), the $n frames written bit-identical"
}
# the master hears of the collector's death itself, or first from a node that could not send
# to it: either way the error names the collector
killrun collector 1 1 "collector (rank 1) died\|cannot reach the collector"
killrun "render nodes" "[2-9]" 3 "every render node died"
no_leftovers /dev/null
echo "sortfirst: ok"
