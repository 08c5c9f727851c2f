#!/usr/bin/env bash
# mural-mpi under Open MPI on this host (doc/mpi.md): the communicator contract over MPI
# (mural-mpitest), then sort-first with every balancer and sort-last with every compositor
# (and the pipelined tree on --compositors) for P = 2, 3, 4 render nodes: meshes bit-identical
# to mural-render's frames, the volume within 1/255, as tests/integration/sortfirst.sh and
# sortlast.sh check over the virtual machine.  Then failures: a render rank that stops
# (the run layer's fault knob) is survived in both modes (sort-last re-partitions over the
# survivors), every frame bit-identical; a rank killed with SIGKILL ends the job (mpirun aborts it)
# and every frame it wrote is whole and right.
# Runs only in an MPI=1 build (make test MPI=1); otherwise skipped: exit 77 with a SKIP: line,
# which scripts/run-tests.sh counts as skipped.  MPI=1 without mural-mpi or mpirun fails.
set -u
BUILD=${BUILD:-build}
if [ ! -x "$BUILD/bin/mural-mpi" ] || ! command -v mpirun > /dev/null; then
  if [ "${MURAL_MPI:-}" = 1 ]; then echo "FAIL: mpi: MPI=1 but $BUILD/bin/mural-mpi or mpirun is missing"; exit 1; fi
  echo "SKIP: mpi: not an MPI build (make test MPI=1 BUILD=build-mpi runs it; doc/mpi.md)"
  exit 77
fi
BIN=$(cd "$BUILD/bin" && pwd)
TBIN=$(cd "$BUILD/tests/tools" && pwd)
WORK=$(mktemp -d /tmp/mural-mpi.XXXXXX)
MPIPID=""
cleanup() {
  [ -n "$MPIPID" ] && kill -TERM "$MPIPID" 2>/dev/null
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
# loopback only; no single-copy (CMA) in containers; this test's own session directory
export OMPI_MCA_btl_vader_single_copy_mechanism=none
export TMPDIR=$WORK
RUN=(mpirun --oversubscribe --mca btl self,vader,tcp --mca btl_tcp_if_include lo
     --mca oob_tcp_if_include lo)
[ "$(id -u)" = 0 ] && RUN+=(--allow-run-as-root)
MPI() { local n=$1; shift; timeout 120 "${RUN[@]}" -n "$n" "$BIN/mural-mpi" "$@" --quiet; }

timeout 120 "${RUN[@]}" -n 4 "$TBIN/mural-mpitest" > "$WORK/log" 2>&1 ||
  { cat "$WORK/log" >&2; fail "mural-mpitest: the communicator contract over MPI"; }
grep -q "4 ranks, 0 failed checks" "$WORK/log" || { cat "$WORK/log" >&2; fail "mural-mpitest said"; }
echo "comm_mpi: contract checks pass on 4 ranks"

cat > "$WORK/s.scene" <<'SCENE'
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
for s in s v; do
  for f in 0 1; do
    "$BIN/mural-render" "$WORK/$s.scene" --frame $f -o "$WORK/$s-ref$f.png" >/dev/null ||
      fail "mural-render $s frame $f"
  done
done
check() {   # check SCENE OUTDIR MAXDIFF WHAT
  for f in 0 1; do
    "$BIN/mural-imgdiff" "$2/000$f.png" "$WORK/$1-ref$f.png" --max-diff "$3" >/dev/null ||
      fail "$4: frame $f differs from mural-render by more than $3"
  done
}
run() {     # run WHAT RANKS SCENE ARGS...: renders into $WORK/WHAT/, stats in $WORK/WHAT.jsonl
  local what=$1 n=$2 scene=$3; shift 3
  MPI "$n" "$WORK/$scene.scene" "$@" -o "$WORK/$what/%04d.png" --stats "$WORK/$what.jsonl" \
    2> "$WORK/log" || { cat "$WORK/log" >&2; fail "$what: mural-mpi failed"; }
  [ "$(wc -l < "$WORK/$what.jsonl")" = 2 ] || fail "$what: expected 2 stats lines"
}

for p in 2 3 4; do
  for b in static dynamic adaptive reactive; do
    run "sf-$p-$b" $((p + 2)) s --balance $b
    check s "$WORK/sf-$p-$b" 0 "sort-first P=$p $b"
  done
  echo "sort-first P=$p: every balancer bit-identical"
done
for c in direct bswap tree; do
  for p in 2 3 4; do
    run "slm-$c-$p" $((p + 2)) s --mode sort-last --compose $c
    check s "$WORK/slm-$c-$p" 0 "sort-last mesh $c P=$p"
    run "slv-$c-$p" $((p + 2)) v --mode sort-last --compose $c
    check v "$WORK/slv-$c-$p" 1 "sort-last volume $c P=$p"
  done
  echo "sort-last $c: meshes bit-identical, volume within 1/255 (P = 2, 3, 4)"
done
for pc in 2:1 3:2 4:2; do
  p=${pc%:*}; k=${pc#*:}
  run "slt-$p-$k" $((p + 2 + k)) s --mode sort-last --compose tree --compositors $k --frames-in-flight 2
  check s "$WORK/slt-$p-$k" 0 "sort-last mesh tree P=$p --compositors $k"
  [ "$(grep -o '"role": "compositor"' "$WORK/slt-$p-$k.jsonl" | wc -l)" = $((2 * k)) ] ||
    fail "tree P=$p: expected $k compositors in each stats line"
  grep -q "+ $k compositors" "$WORK/log" || fail "tree P=$p: summary does not say the compositors"
done
run "sltv-4-2" 8 v --mode sort-last --compose tree --compositors 2
check v "$WORK/sltv-4-2" 1 "sort-last volume tree P=4 --compositors 2"
echo "sort-last tree --compositors: meshes bit-identical (P = 2, 3, 4), volume within 1/255 (P = 4)"

# the volume knob options reach the nodes as with mural render
for f in 0 1; do
  "$BIN/mural-render" "$WORK/v.scene" --frame $f --ert 1 --skip off -o "$WORK/vk-ref$f.png" >/dev/null ||
    fail "mural-render --ert 1 --skip off frame $f"
done
run "slv-knobs" 5 v --mode sort-last --compose bswap --ert 1 --skip off
check vk "$WORK/slv-knobs" 1 "sort-last volume --ert 1 --skip off"
echo "volume knobs: --ert 1 --skip off within 1/255 of mural-render"

# layouts refused before anything runs, by every rank alike (exit 2)
rc=0; MPI 3 "$WORK/s.scene" --compose tree --mode sort-last --compositors 1 -o "$WORK/x/%04d.png" 2> "$WORK/log" || rc=$?
[ $rc = 2 ] && grep -q "need at least 4" "$WORK/log" || { cat "$WORK/log" >&2; fail "too few ranks for a compositor not refused ($rc)"; }
rc=0; MPI 4 "$WORK/s.scene" --min-nodes 2 -o "$WORK/x/%04d.png" 2> "$WORK/log" || rc=$?
[ $rc = 2 ] && grep -q "MPI launcher places the ranks" "$WORK/log" || { cat "$WORK/log" >&2; fail "--min-nodes not refused ($rc)"; }
[ ! -e "$WORK/x" ] || fail "a refused run wrote frames"
echo "bad layouts and options refused (exit 2)"

# a render rank stops at its 2nd task (the run layer's fault knob): sort-first moves its work
cat > "$WORK/k.scene" <<'SCENE'
image 120 90
eye 0 0.3 3.2
near 0.5
far 10
orbit y 0 120 6
mesh builtin:sphere
  scale 0.6
mesh builtin:torus
  scale 0.4
  translate 0.5 0.4 0.3
SCENE
MPI 6 "$WORK/k.scene" --balance dynamic --test-fault 3:2:0 -o "$WORK/kf/%04d.png" 2> "$WORK/klog" ||
  { cat "$WORK/klog" >&2; fail "sort-first: the run failed after rank 3 stopped"; }
grep -q "node 3 died" "$WORK/klog" || { cat "$WORK/klog" >&2; fail "sort-first: rank 3's stop not reported"; }
for f in $(seq 0 5); do
  "$BIN/mural-render" "$WORK/k.scene" --frame $f -o "$WORK/kref$f.png" >/dev/null
  "$BIN/mural-imgdiff" "$WORK/kf/$(printf %04d $f).png" "$WORK/kref$f.png" >/dev/null ||
    fail "sort-first after rank 3 stopped: frame $f differs"
done
echo "sort-first: rank 3 stopped at its 2nd task; reported, 6 frames bit-identical"
# sort-last: the survivors take over the stopped node's share (re-partitioned), every frame
# bit-identical
MPI 6 "$WORK/k.scene" --mode sort-last --test-fault 4:3:0 -o "$WORK/kl/%04d.png" 2> "$WORK/klog" ||
  { cat "$WORK/klog" >&2; fail "sort-last: the run failed after node 4 stopped"; }
grep -q "node 4 died during frame [0-9]*; its share re-partitioned over 3 nodes" "$WORK/klog" ||
  { cat "$WORK/klog" >&2; fail "sort-last: node 4's loss not reported"; }
for f in $(seq 0 5); do
  "$BIN/mural-imgdiff" "$WORK/kl/$(printf %04d $f).png" "$WORK/kref$f.png" >/dev/null ||
    fail "sort-last after node 4 stopped: frame $f differs"
done
echo "sort-last: node 4 stopped at its 3rd frame; re-partitioned over 3, 6 frames bit-identical"
# a rank that hangs (alive, silent for 3 x --timeout): the master gives up after --timeout,
# the job still ends by itself once the rank carries on and sees the stop
t0=$(date +%s)
rc=0; MPI 5 "$WORK/k.scene" --mode sort-last --timeout 2 --test-fault 3:2:3 -o "$WORK/kh/%04d.png" 2> "$WORK/klog" || rc=$?
[ $rc = 1 ] && grep -q "no progress for 2 s" "$WORK/klog" || { cat "$WORK/klog" >&2; fail "hung rank 3: exit $rc, no timeout reported"; }
echo "sort-last: rank 3 hung; the run failed after --timeout 2 ($(( $(date +%s) - t0 )) s in all)"

# kill -9 of a render rank mid-orbit: mpirun ends the job; what was written is whole and right
sed 's/^orbit .*/orbit y 0 360 400/' "$WORK/k.scene" > "$WORK/kk.scene"
"${RUN[@]}" -n 5 "$BIN/mural-mpi" "$WORK/kk.scene" --verbose --quiet -o "$WORK/kk/%04d.png" \
  > "$WORK/kklog" 2>&1 &
MPIPID=$!
victim=""
for _ in $(seq 400); do
  victim=$(sed -n 's/.*mural-mpi: rank 3 pid \([0-9]*\) .*/\1/p' "$WORK/kklog" | head -1)
  [ -n "$victim" ] && [ -f "$WORK/kk/0003.png" ] && break
  sleep 0.05
done
[ -n "$victim" ] && [ -f "$WORK/kk/0003.png" ] || { cat "$WORK/kklog" >&2; fail "rank 3 did not announce itself"; }
kill -KILL "$victim" || fail "could not kill rank 3 (pid $victim)"
rc=0; timeout 60 tail --pid=$MPIPID -f /dev/null || rc=$?
[ $rc = 0 ] || fail "mpirun still running 60 s after rank 3 was killed"
rc=0; wait $MPIPID || rc=$?
MPIPID=""
[ $rc != 0 ] || { cat "$WORK/kklog" >&2; fail "mpirun exited 0 after rank 3 was killed"; }
grep -qi "signal 9\|killed" "$WORK/kklog" || { cat "$WORK/kklog" >&2; fail "mpirun did not say a rank was killed"; }
ls -A "$WORK/kk" | grep -v '^[0-9]*\.png$' && fail "a partial frame file was left"
# frames are written as they complete: one whose tile died with rank 3 is missing, later
# ones may be there (until mpirun ends the job); every file there must be whole and right
n=$(ls "$WORK/kk" | wc -l)
[ "$n" -lt 400 ] || fail "every frame written although rank 3 was killed"
for out in "$WORK"/kk/*.png; do
  f=$(basename "$out" .png); f=$((10#$f))
  "$BIN/mural-render" "$WORK/kk.scene" --frame $f -o "$WORK/kkref.png" >/dev/null
  "$BIN/mural-imgdiff" "$out" "$WORK/kkref.png" >/dev/null || fail "after the kill: frame $f differs"
done
echo "kill -9 of rank 3: mpirun ended the job (exit $rc); the $n frames written are right, none partial"
echo "mpi: ok"
