#!/usr/bin/env bash
# A network-namespace testbed: N test hosts, each a namespace with one veth link to a bridge in
# a hub namespace, every link shaped with tc tbf (default 1gbit) in both directions.
# Hosts get 10.250.0.1..N; those addresses exist only inside the namespaces this script makes
# (nothing leaves the machine).  Needs root and iproute2.
#
#   netns-testbed.sh up N [RATE]     create muraltb-hub and muraltb-h1..hN (RATE e.g. 1gbit)
#   netns-testbed.sh down            delete every namespace this script made
#   netns-testbed.sh exec I CMD...   run CMD inside host I
#   netns-testbed.sh addr I          print host I's address
set -eu
pfx=muraltb
cmd=${1:-}; shift || true
addr() { echo "10.250.0.$1"; }
case "$cmd" in
up)
  n=${1:?N}; rate=${2:-1gbit}
  [ "$(id -u)" = 0 ] || { echo "netns-testbed: needs root" >&2; exit 1; }
  ip netns add $pfx-hub
  ip -n $pfx-hub link set lo up
  ip -n $pfx-hub link add br0 type bridge
  ip -n $pfx-hub link set br0 up
  for i in $(seq 1 "$n"); do
    ns=$pfx-h$i
    ip netns add "$ns"
    ip -n "$ns" link set lo up
    ip link add "mv$i" netns "$ns" type veth peer name "mvh$i" netns $pfx-hub
    ip -n "$ns" addr add "$(addr "$i")/24" dev "mv$i"
    ip -n "$ns" link set "mv$i" up
    ip -n $pfx-hub link set "mvh$i" master br0 up
    # tbf: burst must hold at least one rate-tick worth of bytes; 256k is ample at 1 Gbit/s.
    ip netns exec "$ns" tc qdisc add dev "mv$i" root tbf rate "$rate" burst 256k latency 50ms
    ip netns exec $pfx-hub tc qdisc add dev "mvh$i" root tbf rate "$rate" burst 256k latency 50ms
  done
  echo "netns-testbed: $n hosts at $rate: $(addr 1) .. $(addr "$n")"
  ;;
down)
  for ns in $(ip netns list | awk '{print $1}' | grep -E "^$pfx-(hub|h[0-9]+)$" || true); do
    ip netns del "$ns"
  done
  ;;
exec)
  i=${1:?I}; shift
  exec ip netns exec "$pfx-h$i" "$@"
  ;;
addr) addr "${1:?I}" ;;
*) sed -n '2,12p' "$0"; exit 2 ;;
esac
