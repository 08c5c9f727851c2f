#!/usr/bin/env bash
# Fault injection on a real (namespaced) network (issue 11): four network namespaces joined
# by a bridge, a murald in each (scripts/netns-cluster.sh), the launcher and the collector on
# the first.  A sort-last run of 5 render nodes over a 150-frame orbit, once for each fault on
# a host holding render nodes but not the collector: its link taken down mid-run (its nodes
# fall silent: taken for lost after the deadline from measured frame times), its link shaped
# to 10 Mbit/s with tc tbf mid-run (slower, nothing lost), its daemon and session handler
# SIGKILLed (the host lost).  Each run must end with exit 0 and every frame within 1/255 of
# mural-render, and no task may be left on any host afterwards (the fault undone first: link
# up, rate back; one cluster for the three cases, the daemon kill last).  Skipped (exit 77 with a
# SKIP: line) when not root or namespaces cannot be made; the namespaces are this run's own
# and removed; every run is bounded by timeout.
set -u
BUILD=${BUILD:-build}
BIN=$(cd "$BUILD/bin" && pwd)
export MURAL_NETNS=mf$$ MURAL_RUN=$(mktemp -d /tmp/mural-netns.XXXXXX) MURAL_BIN=$BIN
export MURAL_PROGRAMS=$MURAL_RUN/progs
mkdir -p "$MURAL_PROGRAMS" && cp "$BUILD/libexec/mural/mural-node" "$MURAL_PROGRAMS/"
here=$(cd "$(dirname "$0")/../.." && pwd)
nc="$here/scripts/netns-cluster.sh"
fail() { echo "FAIL: $*" >&2; exit 1; }
if [ "$(id -u)" != 0 ] || ! ip netns add "$MURAL_NETNS-probe" 2>/dev/null; then
  echo "SKIP: netns_faults: needs root and network namespaces (id -u is $(id -u))"
  rm -rf "$MURAL_RUN"; exit 77
fi
ip netns del "$MURAL_NETNS-probe"
P=$MURAL_NETNS
st=$MURAL_RUN/netns-$P
cleanup() {
  for k in 0 1 2 3; do ip -n "$P-h$k" link set eth0 up 2>/dev/null || true; done
  bash "$nc" down > /dev/null 2>&1
  rm -rf "$MURAL_RUN"
}
trap cleanup EXIT
NF=150
cat > "$MURAL_RUN/v.scene" <<SCENE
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
mkdir -p "$MURAL_RUN/ref"
"$BIN/mural-render" "$MURAL_RUN/v.scene" --frames 0:$NF -o "$MURAL_RUN/ref/%04d.png" >/dev/null ||
  fail "mural-render"
bash "$nc" up 4 --rate 1gbit > /dev/null || fail "netns-cluster up"
# settle CASE: the fault undone (link up, rate back); no task may be left
settle() {
  for k in 0 1 2 3; do
    ip -n "$P-h$k" link set eth0 up 2>/dev/null || true
    ip netns exec "$P-h$k" tc qdisc change dev eth0 root tbf rate 1gbit burst 256kb latency 50ms 2>/dev/null || true
  done
  # no task may be left: every murald's children (session handlers) gone, no mural-node
  # whose parent was one of them
  local left k d
  for _ in $(seq 100); do
    left=""
    for k in 0 1 2 3; do
      d=$(cat "$st/murald-$k.pid" 2>/dev/null) || continue
      left="$left$(ps -o pid= --ppid "$d" | tr '\n' ' ')"
    done
    for k in $ORPHANS; do kill -0 "$k" 2>/dev/null && left="$left $k"; done
    [ -z "${left// /}" ] && break
    sleep 0.1
  done
  [ -z "${left// /}" ] || { ps -o pid,ppid,stat,cmd -p "${left// /,}" >&2; fail "$1: processes left:$left"; }
}
# host_of LOG RANK: the namespace index of a rank's task ([tHHHHLLLL]: host HHHH - 1)
host_of() {
  local t; t=$(sed -n "s/^\[t\([0-9]*\)\] mural-node: rank $2 pid.*/\1/p" "$1" | head -1)
  [ -n "$t" ] && echo $((t / 65536 - 1))
}
for what in tbf linkdown killed; do   # killed last: that host's daemon is gone after it
  out=$MURAL_RUN/out-$what; log=$MURAL_RUN/log-$what
  timeout 120 bash "$nc" exec "$BIN/mural" render "$MURAL_RUN/v.scene" --mode sort-last \
    --nodes 5 --compose bswap --hostfile "$st/hosts" --secret "$st/secret" --verbose \
    --timeout 60 -o "$out/%04d.png" 2> "$log" &
  mpid=$!
  for _ in $(seq 600); do [ -f "$out/0003.png" ] && break; sleep 0.05; done
  [ -f "$out/0003.png" ] || { cat "$log" >&2; fail "$what: no frame 3"; }
  [ "$(host_of "$log" 1)" = 0 ] || { cat "$log" >&2; fail "$what: the collector is not on host 0"; }
  victim=""
  for r in 2 3 4 5 6; do h=$(host_of "$log" $r); [ -n "$h" ] && [ "$h" != 0 ] && { victim=$h; break; }; done
  [ -n "$victim" ] || { cat "$log" >&2; fail "$what: no render node off host 0"; }
  ORPHANS=$(sed -n 's/^\[t[0-9]*\] mural-node: rank [0-9]* pid \([0-9]*\).*/\1/p' "$log" | tr '\n' ' ')
  t0=$(date +%s.%N)
  case $what in
    linkdown) ip -n "$P-h$victim" link set eth0 down ;;
    tbf) ip netns exec "$P-h$victim" tc qdisc change dev eth0 root tbf rate 10mbit burst 32kb latency 50ms ;;
    killed)
      d=$(cat "$st/murald-$victim.pid"); rm -f "$st/murald-$victim.pid"
      hs=$(ps -o pid= --ppid "$d")
      kill -KILL "$d" $hs ;;
  esac
  rc=0; wait $mpid || rc=$?
  t=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  [ $rc = 0 ] || { cat "$log" >&2; fail "$what on host $victim: the run failed (exit $rc)"; }
  n=$(ls "$out" | wc -l)
  [ "$n" = $NF ] || fail "$what: $n of $NF frames written"
  for f in $(seq 0 $((NF - 1))); do
    "$BIN/mural-imgdiff" "$out/$(printf %04d "$f").png" "$MURAL_RUN/ref/$(printf %04d "$f").png" \
      --max-diff 1 >/dev/null || fail "$what: frame $f differs from mural-render by more than 1/255"
  done
  lost=$(grep -c "re-partitioned over" "$log")
  case $what in
    tbf) [ "$lost" = 0 ] || { cat "$log" >&2; fail "tbf: a node was taken for lost on a 10 Mbit/s link"; } ;;
    *) [ "$lost" -ge 1 ] || { cat "$log" >&2; fail "$what: no node reported lost"; } ;;
  esac
  echo "$what on host $victim: exit 0 $t s after the fault, all $NF frames within 1/255, $lost re-partition(s)"
  settle "$what"
done
echo "netns_faults: ok"
