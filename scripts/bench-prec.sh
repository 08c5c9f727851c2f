#!/usr/bin/env bash
# Error against time for the wire precision and zlib level of sort-last pieces (issue 6; a
# benchmark, not a test).  Runs build/bench/mural-bench-prec (converters, then every
# compositing strategy on the built-in volume's P = 4 pieces at precision float|half|u8 x
# zlib off|1|6, in one process, one run) and writes doc/bench/sortlast-zprec.csv, the
# stdout table doc/bench/sortlast-zprec.txt and the chart doc/bench/sortlast-zprec.png.
# Usage: scripts/bench-prec.sh [reps] [--out DIR]   (default 7 repetitions, about 30 s)
# Bounded: the benchmark is stopped after 110 s; it runs under flock /tmp/mural-bench.lock
# so parallel benchmarks do not share the CPUs.  Results are copied to DIR only on success.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$here/build/bin
bench=$here/build/bench
out=$here/doc/bench
reps=7
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2;;
    [0-9]*) reps=$1; shift;;
    *) sed -n '2,10p' "$0" >&2; exit 2;;
  esac
done
[ -x "$bench/mural-bench-prec" ] || { echo "bench-prec: $bin/mural-bench-prec missing (run make -j2 benches)" >&2; exit 1; }
work=$(mktemp -d /tmp/zprec.XXXXXX)
trap 'rm -rf "$work"' EXIT
t0=$(date +%s)
flock /tmp/mural-bench.lock timeout 110 "$bench/mural-bench-prec" -c "$work/sortlast-zprec.csv" "$reps" \
  | tee "$work/sortlast-zprec.txt"
mkdir -p "$out"
cp "$work/sortlast-zprec.csv" "$work/sortlast-zprec.txt" "$out/"
if command -v gnuplot > /dev/null; then
  gnuplot -e "dir='$out'" "$here/scripts/bench-prec.gp"
else
  echo "bench-prec: no gnuplot, chart not drawn" >&2
fi
echo "bench-prec: done in $(( $(date +%s) - t0 )) s; results in $out" >&2
