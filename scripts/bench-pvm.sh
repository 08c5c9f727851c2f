#!/usr/bin/env bash
# Mural against PVM 3: runs build/bench/mural-bench-net and scripts/pvm/pvm-bench.c (the same
# round trips, bandwidths and spawns with pvm_send/pvm_recv, default and direct routes) one
# after the other on this machine and prints Mural/PVM ratios.  Needs Debian's pvm and
# pvm-dev; prints a message and exits 0 when they are missing or a pvmd of this user is
# already running (it only ever halts the pvmd it started).  Usage: bench-pvm.sh [BUILD]
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")/.." && pwd)
if [ ! -f /usr/include/pvm3.h ] || ! command -v pvm > /dev/null; then
  echo "bench-pvm: pvm/pvm-dev not installed; skipped"; exit 0
fi
if ls /tmp/pvmd."$(id -u)" > /dev/null 2>&1; then
  echo "bench-pvm: a pvmd of this user seems to run (/tmp/pvmd.$(id -u)); skipped"; exit 0
fi
work=$(mktemp -d /tmp/mural-pvm.XXXXXX)
export PVM_ROOT=${PVM_ROOT:-/usr/lib/pvm3}
export PVM_ARCH=$(pvmgetarch)
[ "$(id -u)" = 0 ] && export PVM_ALLOW_ROOT=1
started=0
cleanup() {
  [ "$started" = 1 ] && { echo halt | timeout 10 pvm; } > /dev/null 2>&1
  rm -rf "$work"
}
trap cleanup EXIT
cc -O2 -o "$work/pvm-bench" "$here/scripts/pvm/pvm-bench.c" -lpvm3 || { echo "bench-pvm: build failed"; exit 1; }
printf '* ep=%s\n%s\n' "$work" "$(hostname)" > "$work/hostfile"
echo "== mural-bench-net"
timeout 900 "$build/bench/mural-bench-net" --kv > "$work/mural.txt" || { cat "$work/mural.txt"; exit 1; }
grep -v '^mural ' "$work/mural.txt"
(echo quit | timeout 30 pvm "$work/hostfile" > /dev/null 2>&1) && started=1
echo "== pvm-bench (PVM $(dpkg-query -W -f="\${Version}" pvm 2>/dev/null))"
(cd "$work" && timeout 900 ./pvm-bench pvm-bench) > "$work/pvm.txt" || { cat "$work/pvm.txt"; exit 1; }
echo "== Mural / PVM 3 (time ratios < 1 and bandwidth ratios > 1 favour Mural)"
awk '
  $1 == "mural" { m[$2] = $3 }
  $1 == "pvm" && NF == 4 { p[$2 "/" $3] = $4 }
  $1 == "pvm" && NF == 3 { p["spawn/" $2] = $3 }
  END {
    n = split("rtt8 rtt1k bw64 bw1024 bw16384 bw65536", k, " ")
    printf "  %-10s %10s %12s %12s %9s %9s\n", "measure", "mural", "pvm default", "pvm direct", "/default", "/direct"
    for (i = 1; i <= n; i++) {
      d = p["default/" k[i]]; r = p["direct/" k[i]]
      printf "  %-10s %10s %12s %12s %8.2fx %8.2fx\n", k[i], m[k[i]], d, r, m[k[i]] / d, m[k[i]] / r
    }
    printf "  %-10s %10s %12s %12s %8.2fx\n", "spawn1 ms", m["spawn1"], p["spawn/spawn1"], "", m["spawn1"] / p["spawn/spawn1"]
    printf "  %-10s %10s %12s %12s %8.2fx\n", "spawn16 ms", m["spawn16"], p["spawn/spawn16"], "", m["spawn16"] / p["spawn/spawn16"]
    print "  (rtt in us, bandwidth in MB/s)"
  }' "$work/mural.txt" "$work/pvm.txt"
