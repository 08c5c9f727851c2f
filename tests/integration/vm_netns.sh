#!/usr/bin/env bash
# The ring and the all-to-all exchange across three network namespaces joined by a bridge,
# 1 Gbit/s shaped links (scripts/netns-cluster.sh).  Skipped (exit 77 with a SKIP: line, which
# scripts/run-tests.sh counts as skipped) when not root or namespaces cannot be made.  The
# namespaces are unique to this run and removed.
set -u
BUILD=${BUILD:-build}
BIN=$(cd "$BUILD/bin" && pwd)
TBIN=$(cd "$BUILD/tests/tools" && pwd)
export MURAL_NETNS=mt$$ MURAL_RUN=$(mktemp -d /tmp/mural-netns.XXXXXX) MURAL_BIN=$BIN
export MURAL_PROGRAMS=$MURAL_RUN/progs
mkdir -p "$MURAL_PROGRAMS" && cp "$BUILD/libexec/mural/mural-node" "$TBIN/mural-vmtest" "$MURAL_PROGRAMS/"
here=$(cd "$(dirname "$0")/../.." && pwd)
nc="$here/scripts/netns-cluster.sh"
if [ "$(id -u)" != 0 ] || ! ip netns add "$MURAL_NETNS-probe" 2>/dev/null; then
  echo "SKIP: vm_netns: needs root and network namespaces (id -u is $(id -u))"
  rm -rf "$MURAL_RUN"; exit 77
fi
ip netns del "$MURAL_NETNS-probe"
trap 'bash "$nc" down > /dev/null 2>&1; rm -rf "$MURAL_RUN"' EXIT
bash "$nc" up 3 --rate 1gbit > /dev/null || { echo "FAIL: netns-cluster up"; exit 1; }
st=$MURAL_RUN/netns-$MURAL_NETNS
for t in ring alltoall; do
  timeout 240 bash "$nc" exec "$TBIN/mural-vmtest" --hosts "$st/hosts" --secret "$st/secret" \
    --pids "$st/pids-$t" "$t" > "$st/out" 2>&1 || { cat "$st/out"; echo "FAIL: $t over netns"; exit 1; }
  grep -v '^\[t' "$st/out"
  for p in $(cat "$st/pids-$t"); do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -0 "$p" 2>/dev/null && { echo "FAIL: task pid $p left after $t"; exit 1; }
  done
done
echo "vm_netns: ok"
