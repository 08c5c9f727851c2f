#!/usr/bin/env bash
# MPI benchmark (issue 19; a benchmark, not a test).  Writes doc/bench/mpi-net.csv and
# doc/bench/mpi-frames.csv:
#   (a) message layer: 8 B and 1 KiB round trip, 64 KiB .. 64 MiB bandwidth of Mural's task
#       library (mural-bench-net, with its raw TCP baseline) and of Open MPI
#       (mpirun -n 2 mural-bench-mpi: plain MPI_Send/MPI_Recv and comm_mpi) over shared
#       memory (btl vader) and over loopback TCP (btl tcp), in alternating rounds, best kept;
#   (b) frames: the same scenes and P = 2, 3, 4 render nodes, sort-first (dynamic) on a mesh
#       and sort-last (bswap) on a volume, by `mural render` over the virtual machine (comm_vm,
#       two murald on 127.0.0.1) and by `mpirun mural-mpi` (comm_mpi, vader and tcp): steady
#       frame time (T(F frames) - T(2 frames)) / (F - 2) from the run times the launchers
#       report (--orbit y:0:90:F), and the bytes the render nodes sent per frame (--stats);
#   both also on the netns testbed (scripts/netns-cluster.sh: 6 namespaces, links shaped to
#   1 Gbit/s, one rank or task per namespace): `mural render` from namespace 0, and mpirun
#   from namespace 0 starting its daemons in the others through a tiny rsh agent
#   (ip netns exec; a hostname of its own per namespace, so Open MPI sees six hosts).
# Usage: scripts/bench-mpi.sh [--quick] [--no-netns] [--build DIR] [--out DIR]
#   --quick     1 round in (a), 5 frames per run (a smoke run) (default: 2 rounds, 20 frames)
#   --no-netns  loopback only (the testbed needs root and iproute2)
#   --build     an MPI=1 build with benchmarks (default build-mpi: make MPI=1 BUILD=build-mpi all benches)
# Bounded: every run has a timeout, the whole script stops after 14 minutes.  The daemons
# (127.0.0.1:7971-7972) and namespaces (mpb-*) are this script's own and removed on exit; only
# pids it started are signalled.  Heavy runs take /tmp/mural-bench.lock so parallel benchmarks
# do not share the CPUs.
set -eu
if [ -z "${MPB_BOUNDED:-}" ]; then MPB_BOUNDED=1 exec timeout 840 "$0" "$@"; fi
here=$(cd "$(dirname "$0")/.." && pwd)
build=$here/build-mpi out=$here/doc/bench rounds=2 frames=20 netns=1
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) rounds=1; frames=5; shift;;
    --no-netns) netns=0; shift;;
    --build) build=$(cd "$2" && pwd); shift 2;;
    --out) out=$2; shift 2;;
    *) sed -n '2,27p' "$0" >&2; exit 2;;
  esac
done
bin=$build/bin bench=$build/bench
for t in bin/mural bin/murald bin/mural-mpi libexec/mural/mural-node bench/mural-bench-net bench/mural-bench-mpi; do
  [ -x "$build/$t" ] || { echo "bench-mpi: $build/$t missing (make MPI=1 BUILD=build-mpi all benches)" >&2; exit 1; }
done
if [ "$netns" = 1 ] && { [ "$(id -u)" != 0 ] || ! command -v ip > /dev/null; }; then
  echo "bench-mpi: not root or no iproute2: netns runs skipped" >&2; netns=0
fi
mkdir -p "$out"
work=$(mktemp -d /tmp/mpibench.XXXXXX)
lock=/tmp/mural-bench.lock
lo_up=0 ns_up=0
ns() { MURAL_RUN=$work/ns MURAL_NETNS=mpb MURAL_BIN=$bin "$here/scripts/netns-cluster.sh" "$@"; }
cleanup() {
  set +e
  [ "$lo_up" = 1 ] && MURAL_RUN=$work/lo MURAL_BIN=$bin "$here/scripts/local-cluster.sh" down > /dev/null
  [ "$ns_up" = 1 ] && ns down > /dev/null
  rm -rf "$work"
}
trap cleanup EXIT
trap 'echo "bench-mpi: interrupted" >&2; exit 130' INT TERM
export OMPI_MCA_btl_vader_single_copy_mechanism=none TMPDIR=$work
MPIBASE=(mpirun --oversubscribe)
[ "$(id -u)" = 0 ] && MPIBASE+=(--allow-run-as-root)
MPIRUN=("${MPIBASE[@]}" --mca btl_tcp_if_include lo --mca oob_tcp_if_include lo)
btl_of() { [ "$1" = shm ] && echo self,vader || echo self,tcp; }
if [ "$netns" = 1 ]; then
  mkdir -p "$work/ns" && chmod 700 "$work/ns"
  ns up 6 --rate 1gbit > /dev/null; ns_up=1
  sed 's/slots=2/slots=1/' "$work/ns/netns-mpb/hosts" > "$work/vm-nshosts"
  for k in 0 1 2 3 4 5; do echo "10.77.0.$((k + 1)) slots=1"; done > "$work/mpi-nshosts"
  # Open MPI's rsh agent: "AGENT HOST COMMAND...": the command in that host's namespace
  cat > "$work/nsrsh" <<'AGENT'
#!/bin/bash
host=$1; shift
k=$(( ${host##*.} - 1 ))
exec ip netns exec "mpb-h$k" unshare --uts sh -c "hostname mpbh$k; $*"
AGENT
  chmod 755 "$work/nsrsh"
fi
# mpi_ns ARGS...: mpirun from namespace 0 over the testbed (TCP only, its addresses only),
# under the lock, at most 300 s
mpi_ns() {
  flock "$lock" timeout 300 ip netns exec mpb-h0 unshare --uts sh -c 'hostname mpbh0; exec "$@"' sh \
    "${MPIBASE[@]}" --hostfile "$work/mpi-nshosts" --mca plm_rsh_agent "$work/nsrsh" \
    --mca btl self,tcp --mca btl_tcp_if_include 10.77.0.0/24 --mca oob_tcp_if_include 10.77.0.0/24 "$@"
}

# ---- (a) message layer ----
q=""; [ "$rounds" = 1 ] && q=--quick
: > "$work/kv"
for k in $(seq "$rounds"); do
  echo "(a) round $k/$rounds" >&2
  flock "$lock" timeout 200 "$bench/mural-bench-net" --quick --kv | sed -n 's/^mural /vm /p' >> "$work/kv"
  for net in shm tcp; do
    flock "$lock" timeout 200 "${MPIRUN[@]}" --mca btl "$(btl_of $net)" -n 2 "$bench/mural-bench-mpi" \
      --quick --kv | sed -n "s/^\(mpi\|comm_mpi\) /\1-$net /p" >> "$work/kv"
  done
  if [ "$netns" = 1 ]; then
    mpi_ns -n 2 "$bench/mural-bench-mpi" --quick --kv |
      sed -n "s/^\(mpi\|comm_mpi\) /\1-netns /p" >> "$work/kv"
  fi
done
# best of the rounds: least round trip, most bandwidth
awk 'BEGIN { print "layer,measure,value,unit" }
     { k = $1 "," $2; v = $3 + 0; lower = ($2 ~ /^rtt/ || $2 ~ /^spawn/)
       if (!(k in best) || (lower && v < best[k]) || (!lower && v > best[k])) best[k] = v
       if (!(k in order)) { order[k] = ++n; keys[n] = k } }
     END { for (i = 1; i <= n; i++) { k = keys[i]; split(k, p, ",")
             u = p[2] ~ /^rtt/ ? "us" : p[2] ~ /^spawn/ ? "ms" : "MB/s"
             printf "%s,%s,%s\n", k, best[k], u } }' "$work/kv" > "$work/mpi-net.csv"

# ---- (b) frames ----
cat > "$work/m.scene" <<'SCENE'
image 480 360
background 0.1 0.1 0.2
eye 0 0.4 3.4
near 0.5
far 10
orbit y 0 90 10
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
cat > "$work/v.scene" <<'SCENE'
image 192 144
eye 0.8 0.9 3.6
near 0.1
far 10
orbit y 0 90 10
volume builtin:blobs
  tf 0 0 0 0 0
  tf 0.2 0.9 0.4 0.1 0
  tf 0.4 1 0.5 0.1 0.05
  tf 0.7 1 0.8 0.5 0.3
  tf 1 1 1 1 0.8
  tf_unit 0.02
  shade on
SCENE
MURAL_RUN=$work/lo MURAL_BIN=$bin "$here/scripts/local-cluster.sh" up 2 --base-port 7971 > /dev/null; lo_up=1
# one COMM MODE P NFRAMES: a run; prints "seconds bytes_per_frame"
one() {
  local comm=$1 mode=$2 p=$3 nf=$4 d=$work/r-$1-$2-$3-$4 scene args
  if [ "$mode" = sort-first ]; then scene=m; args=(--balance dynamic); else scene=v; args=(--mode sort-last --compose bswap); fi
  args+=(--orbit "y:0:90:$nf" --timeout 60 --quiet -o "$d/%04d.png" --stats "$d.jsonl")
  if [ "$comm" = vm ]; then
    MURAL_RUN=$work/lo flock "$lock" timeout 120 "$bin/mural" render "$work/$scene.scene" --nodes "$p" "${args[@]}" 2> "$d.log"
  elif [ "$comm" = vm-netns ]; then
    flock "$lock" timeout 120 ip netns exec mpb-h0 "$bin/mural" render "$work/$scene.scene" --nodes "$p" \
      --hostfile "$work/vm-nshosts" --secret "$work/ns/netns-mpb/secret" "${args[@]}" 2> "$d.log"
  elif [ "$comm" = mpi-netns ]; then
    mpi_ns -n $((p + 2)) "$bin/mural-mpi" "$work/$scene.scene" "${args[@]}" 2> "$d.log"
  else
    flock "$lock" timeout 120 "${MPIRUN[@]}" --mca btl "$(btl_of "${comm#mpi-}")" -n $((p + 2)) \
      "$bin/mural-mpi" "$work/$scene.scene" "${args[@]}" 2> "$d.log"
  fi || { cat "$d.log" >&2; echo "bench-mpi: $comm $mode P=$p failed" >&2; exit 1; }
  local t b
  t=$(sed -n 's/^mural: [0-9]* frames in \([0-9.]*\) s.*/\1/p' "$d.log")
  b=$(python3 -c '
import json, sys
ls = [json.loads(l) for l in open(sys.argv[1])]
tot = sum(l["bytes"] if "bytes" in l else sum(n["bytes_sent"] for n in l["nodes"]) for l in ls)
print(int(tot / len(ls)))' "$d.jsonl")
  echo "$t $b"
}
echo "comm,mode,P,frame_s,bytes_per_frame" > "$work/mpi-frames.csv"
for mode in sort-first sort-last; do
  for p in 2 3 4; do
    comms="vm mpi-shm mpi-tcp"; [ "$netns" = 1 ] && comms="$comms vm-netns mpi-netns"
    for comm in $comms; do
      echo "(b) $comm $mode P=$p" >&2
      read -r ts _ < <(one "$comm" "$mode" "$p" 2)
      read -r tf bf < <(one "$comm" "$mode" "$p" "$frames")
      python3 -c 'import sys; print("%s,%s,%s,%.4f,%s" % (sys.argv[1], sys.argv[2], sys.argv[3], (float(sys.argv[4]) - float(sys.argv[5])) / (int(sys.argv[6]) - 2), sys.argv[7]))' \
        "$comm" "$mode" "$p" "$tf" "$ts" "$frames" "$bf" >> "$work/mpi-frames.csv"
    done
  done
done
cp "$work/mpi-net.csv" "$work/mpi-frames.csv" "$out/"
echo "bench-mpi: wrote $out/mpi-net.csv and $out/mpi-frames.csv (load: $(cut -d' ' -f1-3 /proc/loadavg))" >&2
column -s, -t "$out/mpi-net.csv"; echo; column -s, -t "$out/mpi-frames.csv"
