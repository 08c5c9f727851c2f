#!/usr/bin/env bash
# Runs every benchmark program (BUILD/bench/mural-bench-*) in turn.  Benchmarks print ratios
# against baselines measured in the same run; they are not tests and never fail the build on
# a slow number.
set -u
build=${1:-build}
rc=0
for b in "$build"/bench/mural-bench-*; do
  [ -x "$b" ] || continue
  echo "== $(basename "$b")"
  "$b" || rc=1
done
exit $rc
