#!/usr/bin/env bash
# mural session (doc/session.md) across real daemons: a script that uses every command, with
# bad commands and arguments that answer "error: ..." and leave the session going; frames of
# a session bit-identical (mesh) or within 1/255 (liver volume) to mural-render's of the same
# parameters; nodes that read no data after the first load (a camera change and a transfer-
# function change); two sessions at once driven by `mural send`, the control socket's mode;
# a render node killed in a session (sort-first and sort-last go on with the survivor);
# a session closed by `mural send ... close` in the middle of a render.
. "$(dirname "$0")/vm_common.inc"
start_daemon 127.0.0.1
start_daemon 127.0.0.2
export MURAL_RUN=$WORK/run
mkdir -m 700 "$MURAL_RUN"
DATA=$(cd tests/data && pwd)
SPIDS=()
trap 'for p in "${SPIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done; cleanup' EXIT
S() { timeout 60 "$BIN/mural" session --hostfile "$WORK/hosts" --secret "$WORK/secret" "$@"; }
cat > "$WORK/mesh.scene" <<SCENE
image 160 120
eye 0 0.2 2.5
near 0.5
far 10
mesh $DATA/bunny.ply
  color 0.85 0.75 0.6
  cull back
SCENE
sed -e "s#\.\./tests/data#$DATA#" -e 's/^image .*/image 96 96/' scenes/liver.scene > "$WORK/liver.scene"

# 1. every command, bad ones in between; mesh frames against mural-render
cat > "$WORK/s1" <<S
hosts
render frame
set -nodes 2
open
load $WORK/nope.scene
load $WORK/mesh.scene
set -bogus 3
set -mode sideways
set -image 0x5
output -o $WORK/m/f%02d.png
render frame
camera eye 0.4 0.3 2 fov 35
camera eye 1 2
render rotation y 0,60:3
render rotation y 0,60
tf 0 0 0 0 0 0 1 1 1 1 1
flurb
output none
render frame
stats
close
render frame
open
output -o $WORK/m/g%02d.png
render frame
quit
S
S "$WORK/s1" > "$WORK/r1" 2> "$WORK/e1" || { cat "$WORK/e1" >&2; fail "session 1 exited $?"; }
cat "$WORK/r1"
exp="ok error ok ok error ok error error error ok ok ok error ok error error error ok ok ok ok error ok ok ok ok"
got=$(awk '{print ($1 == "ok") ? "ok" : "error"}' "$WORK/r1" | tr '\n' ' ' | sed 's/ $//')
[ "$got" = "$exp" ] || fail "session 1 answers: got '$got', expected '$exp'"
[ "$(wc -l < "$WORK/r1")" -eq 26 ] || fail "one answer per command"
grep -q "^ok render 3 frames" "$WORK/r1" || fail "rotation of 3 frames"
grep -q "reuses 2" "$WORK/r1" || fail "the second render reused both nodes' data"
{ cat "$WORK/mesh.scene"; echo "orbit y 0 0 1"; } > "$WORK/ref0.scene"
{ cat "$WORK/mesh.scene"; echo "eye 0.4 0.3 2"; echo "fov 35"; echo "orbit y 0 60 3"; } > "$WORK/ref1.scene"
"$BIN/mural-render" "$WORK/ref0.scene" --frame 0 -o "$WORK/ref0.png" >/dev/null || fail "mural-render"
for f in 0 1 2; do
  "$BIN/mural-render" "$WORK/ref1.scene" --frame $f -o "$WORK/ref1-$f.png" >/dev/null || fail "mural-render $f"
  "$BIN/mural-imgdiff" "$WORK/m/f0$f.png" "$WORK/ref1-$f.png" >/dev/null || fail "rotation frame $f differs"
done
"$BIN/mural-imgdiff" "$WORK/m/g00.png" "$WORK/ref1-0.png" >/dev/null || fail "frame after re-open (camera kept) differs"
grep -q "t[0-9]* node read [1-9][0-9]* B holds" "$WORK/r1" || fail "stats: bytes read per node"

# 2. the liver: camera and tf changes read nothing more; frames within 1/255 of mural-render
cat > "$WORK/s2" <<S
set -nodes 2
open
load $WORK/liver.scene
output -o $WORK/v/a%02d.png
render frame
stats
camera eye 135 -300 300
output -o $WORK/v/b%02d.png
render frame
tf 0 0 0 0 0 0 80 0 0 0 0 84 1 0.3 0.2 0.2 127 0.3 0.45 0.95 0.8 255 1 1 1 1
output -o $WORK/v/c%02d.png
render frame
stats
set -mode sort-last
output -o $WORK/v/d%02d.png
render frame
quit
S
S "$WORK/s2" > "$WORK/r2" 2> "$WORK/e2" || { cat "$WORK/e2" >&2; fail "session 2 exited"; }
cat "$WORK/r2"
[ "$(grep -c '^ok' "$WORK/r2")" -eq 17 ] || fail "session 2: every command ok"
r1=$(sed -n 6p "$WORK/r2" | grep -o 'node read [0-9]*' | tr '\n' ' ')
r2=$(sed -n 13p "$WORK/r2" | grep -o 'node read [0-9]*' | tr '\n' ' ')
[ -n "$r1" ] && [ "$r1" = "$r2" ] || fail "nodes read data after the first load: '$r1' then '$r2'"
sed -n 13p "$WORK/r2" | grep -q "reuses 2 reprepares 1" || fail "tf change: re-prepared, not reloaded"
tfl=$(printf 'tf %s %s %s %s %s\n' 0 0 0 0 0  80 0 0 0 0  84 1 0.3 0.2 0.2  127 0.3 0.45 0.95 0.8  255 1 1 1 1)
{ cat "$WORK/liver.scene"; echo "orbit y 0 0 1"; } > "$WORK/lv0.scene"
{ cat "$WORK/liver.scene"; echo "eye 135 -300 300"; echo "orbit y 0 0 1"; } > "$WORK/lv1.scene"
{ grep -v '^tf' "$WORK/liver.scene"; echo "$tfl"; echo "eye 135 -300 300"; echo "orbit y 0 0 1"; } > "$WORK/lv2.scene"
for k in 0:a 1:b 2:c 2:d; do
  n=${k%%:*}; l=${k##*:}
  "$BIN/mural-render" "$WORK/lv$n.scene" --frame 0 -o "$WORK/lv$n.png" >/dev/null || fail "mural-render lv$n"
  "$BIN/mural-imgdiff" "$WORK/v/${l}00.png" "$WORK/lv$n.png" --max-diff 1 >/dev/null ||
    fail "liver frame $l differs from mural-render by more than 1/255"
done
cmp -s "$WORK/v/b00.png" "$WORK/v/c00.png" && fail "the tf change changed nothing"

# 3. two sessions at once through the control socket; its mode
S --name one --nodes 1 --no-input > "$WORK/o1" 2>&1 & SPIDS+=($!)
S --name two --nodes 2 --no-input > "$WORK/o2" 2>&1 & SPIDS+=($!)
for _ in $(seq 100); do
  [ -S "$MURAL_RUN/session-one.sock" ] && [ -S "$MURAL_RUN/session-two.sock" ] && break; sleep 0.1
done
for n in one two; do
  m=$(stat -c %a "$MURAL_RUN/session-$n.sock") || fail "no socket for $n"
  [ "$m" = 600 ] || fail "socket of $n has mode $m, expected 600"
done
snd() { timeout 60 "$BIN/mural" send "$@"; }
snd one open | grep -q "^ok open 1 nodes" || fail "send one open"
snd two open | grep -q "^ok open 2 nodes" || fail "send two open"
snd one load "$WORK/mesh.scene" >/dev/null || fail "send one load"
snd two load "$WORK/liver.scene" >/dev/null || fail "send two load"
snd one output -o "$WORK/t1/%02d.png" >/dev/null && snd two output -o "$WORK/t2/%02d.png" >/dev/null || fail "output"
sed "s#$DATA/bunny.ply#$WORK/missing.ply#" "$WORK/mesh.scene" > "$WORK/missing.scene"
snd one load "$WORK/missing.scene" >/dev/null || fail "load (the nodes read the mesh)"
snd one render frame > "$WORK/x"; [ $? -eq 1 ] && grep -q "^error: render: .*missing.ply" "$WORK/x" ||
  fail "a render whose mesh is missing must fail with its name: $(cat "$WORK/x")"
snd one load "$WORK/mesh.scene" >/dev/null || fail "load after the failed render"
snd one render frame | grep -q "^ok render 1 frames" || fail "send one render (after a failed one)"
snd two render frame | grep -q "^ok render 1 frames" || fail "send two render"
snd one bogus > "$WORK/x"; [ $? -eq 1 ] && grep -q "^error: unknown command" "$WORK/x" || fail "send: bad command"
snd nosuch hosts 2>/dev/null; [ $? -eq 3 ] || fail "send to a missing session must exit 3"
"$BIN/mural-imgdiff" "$WORK/t1/00.png" "$WORK/ref0.png" >/dev/null || fail "session one's frame"
"$BIN/mural-imgdiff" "$WORK/t2/00.png" "$WORK/lv0.png" --max-diff 1 >/dev/null || fail "session two's frame"

# 4. a render node killed in session two: sort-first, then sort-last, go on with the survivor
snd two stats > "$WORK/st"; nodes_tids=$(grep -o 't[0-9]* node' "$WORK/st" | wc -l)
[ "$nodes_tids" -eq 2 ] || fail "session two should have 2 nodes: $(cat "$WORK/st")"
victim=$(grep -o 'node read [0-9]* B holds [0-9]* B loads [0-9]* reuses [0-9]* reprepares [0-9]* pid [0-9]*' "$WORK/st" | tail -1 | awk '{print $NF}')
[ -n "$victim" ] || fail "no node pid in stats: $(cat "$WORK/st")"
kill -KILL "$victim"
sleep 0.5
snd two output -o "$WORK/t3/%02d.png" >/dev/null
snd two render frame > "$WORK/k1"; cat "$WORK/k1"
grep -q "^ok render 1 frames.* 1 nodes" "$WORK/k1" || fail "sort-first after a node was killed: $(cat "$WORK/k1")"
"$BIN/mural-imgdiff" "$WORK/t3/00.png" "$WORK/lv0.png" --max-diff 1 >/dev/null || fail "frame with the survivor"
snd two stats | grep -q "nodes 1 of 2 live" || fail "stats must say a node was lost"
snd two set -mode sort-last >/dev/null || fail "set sort-last"
snd two output -o "$WORK/t4/%02d.png" >/dev/null
snd two render frame > "$WORK/k2"; cat "$WORK/k2"
grep -q "^ok render 1 frames.* 1 nodes" "$WORK/k2" || fail "sort-last on the survivor: $(cat "$WORK/k2")"
"$BIN/mural-imgdiff" "$WORK/t4/00.png" "$WORK/lv0.png" --max-diff 1 >/dev/null || fail "sort-last frame on the survivor"
snd two set -mode sort-first >/dev/null
snd two open >/dev/null && snd two render frame | grep -q "^ok render 1 frames.* 2 nodes" ||
  fail "a render after open again"

# 5. a session closed in the middle of a long render
snd one output none >/dev/null
( snd one render rotation y 0,359:2000 > "$WORK/long" ) &
lp=$!
sleep 1.5
snd one close > "$WORK/cl"; cat "$WORK/cl"
grep -q "^ok closing" "$WORK/cl" || fail "close during a render: $(cat "$WORK/cl")"
wait $lp
grep -q "^error: render: .*closed" "$WORK/long" || fail "the long render must end as closed: $(cat "$WORK/long")"
for _ in $(seq 100); do kill -0 "${SPIDS[0]}" 2>/dev/null || break; sleep 0.1; done
kill -0 "${SPIDS[0]}" 2>/dev/null && fail "session one still running after close"
[ -e "$MURAL_RUN/session-one.sock" ] && fail "session one left its socket"
snd two quit | grep -q "^ok quit" || fail "quit two"
for _ in $(seq 100); do kill -0 "${SPIDS[1]}" 2>/dev/null || break; sleep 0.1; done
sleep 0.5
pgrep -f "mural-node --session" >/dev/null && { pgrep -af "mural-node --session" >&2; fail "session nodes left behind"; }
echo "session: ok"
