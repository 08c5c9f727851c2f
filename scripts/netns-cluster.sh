#!/usr/bin/env bash
# A cluster of network namespaces on one machine, for tests with a real (shaped) network:
#   netns-cluster.sh up N [--rate 1gbit] [--bin DIR] [--programs DIR]   N hosts, a murald in each
#   netns-cluster.sh exec CMD...                        run CMD in host 0 (the launcher's node)
#   netns-cluster.sh down
# Topology: namespaces ${P}-h0 .. ${P}-h(N-1), each with eth0 = 10.77.0.(k+1)/24, joined by
# veth pairs to bridge br0 in namespace ${P}-sw; egress of every eth0 shaped with tc tbf.
# Nothing is added to the root namespace.  P = ${MURAL_NETNS:-mural}.  State (secret, hostfile
# "hosts", pidfiles, logs) in RUN/netns-$P, RUN the private run directory of scripts/rundir.sh.
# Needs root (exits 77 with a message otherwise).
set -eu
P=${MURAL_NETNS:-mural}
here=$(cd "$(dirname "$0")/.." && pwd)
. "$here/scripts/rundir.sh"
bin=${MURAL_BIN:-$here/build/bin}
progs=${MURAL_PROGRAMS:-}   # the program directory (default: murald's, ../libexec/mural)
need_root() {
  if [ "$(id -u)" != 0 ] || ! command -v ip > /dev/null; then
    echo "netns-cluster: needs root and iproute2; skipped" >&2; exit 77
  fi
}
cmd=${1:-}; shift || true
case "$cmd" in
up) run=$(mural_rundir create)/netns-$P || exit 1 ;;
exec|down) run=$(mural_rundir)/netns-$P || exit 1 ;;
esac
case "$cmd" in
up)
  need_root
  n=${1:?usage: netns-cluster.sh up N [--rate R]}; shift
  rate=1gbit
  while [ $# -gt 0 ]; do
    case "$1" in
      --rate) rate=$2; shift 2;;
      --bin) bin=$2; shift 2;;
      --programs) progs=$2; shift 2;;
      *) echo "unknown option $1" >&2; exit 2;;
    esac
  done
  [ "$n" -ge 1 ] && [ "$n" -le 200 ] || { echo "N must be 1..200" >&2; exit 2; }
  mkdir -p "$run"; chmod 700 "$run"
  (umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$run/secret")
  echo "$n" > "$run/n"
  ip netns add "$P-sw"
  ip -n "$P-sw" link set lo up
  ip -n "$P-sw" link add br0 type bridge
  ip -n "$P-sw" link set br0 up
  : > "$run/hosts"
  for k in $(seq 0 $((n - 1))); do
    ns=$P-h$k; addr=10.77.0.$((k + 1))
    ip netns add "$ns"
    ip -n "$ns" link set lo up
    ip -n "$P-sw" link add "sw$k" type veth peer name eth0 netns "$ns"
    ip -n "$P-sw" link set "sw$k" master br0 up
    ip -n "$ns" addr add "$addr/24" dev eth0
    ip -n "$ns" link set eth0 up
    ip netns exec "$ns" tc qdisc add dev eth0 root tbf rate "$rate" burst 256kb latency 50ms
    ip netns exec "$ns" "$bin/murald" --bind "$addr" --port 7421 --secret "$run/secret" \
      ${progs:+--programs "$progs"} --pidfile "$run/murald-$k.pid" --log "$run/murald-$k.log"
    echo "$addr:7421 slots=2" >> "$run/hosts"
  done
  for k in $(seq 0 $((n - 1))); do
    for _ in $(seq 100); do [ -s "$run/murald-$k.pid" ] && break; sleep 0.05; done
  done
  echo "$n namespaces up ($rate); hostfile $run/hosts; run launchers with: $0 exec CMD"
  ;;
exec)
  need_root
  exec ip netns exec "$P-h0" "$@"
  ;;
down)
  need_root
  for p in "$run"/murald-*.pid; do
    [ -f "$p" ] || continue
    "$bin/murald" --stop --pidfile "$p" || true
    rm -f "$p"
  done
  n=$(cat "$run/n" 2>/dev/null || echo 0)
  for k in $(seq 0 $((n - 1))); do ip netns del "$P-h$k" 2>/dev/null || true; done
  ip netns del "$P-sw" 2>/dev/null || true
  rm -rf "$run"
  echo "netns cluster $P down"
  ;;
*)
  echo "usage: netns-cluster.sh up N [--rate 1gbit] [--bin DIR] [--programs DIR] | exec CMD... | down" >&2
  exit 2;;
esac
