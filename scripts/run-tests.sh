#!/usr/bin/env bash
# Runs the unit-test drivers, replays the fuzz corpora and (for "all") the integration tests.
# Usage: run-tests.sh BUILD unit|all.  Closing line: "tests: N passed, N failed, N skipped".
#
# Skips are never silent (doc/stability.md, "Skips"):
# - a test program that exits 77 (the Automake convention) was skipped as a whole: it counts
#   as skipped, not passed, and its "SKIP: reason" line is shown;
# - every "SKIP: reason" line in the output of a program that passed is a skipped part (a
#   cmocka case that called MURAL_SKIP, a section of an integration script): each counts as
#   one skipped and is shown next to the PASS line.
set -u
build=${1:-build}; what=${2:-all}
pass=0; fail=0; skipped=0; failed=()
# Sanitizer builds: leaks inside Mesa are suppressed (tests/lsan.supp), ours are not.
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
run() { # name, command...
  local name=$1; shift
  local log rc=0; log=$(mktemp)
  timeout 600 "$@" >"$log" 2>&1 || rc=$?
  if [ "$rc" -eq 77 ]; then
    skipped=$((skipped+1)); printf 'SKIP %s\n' "$name"
    grep '^SKIP: ' "$log" | sed 's/^/    /'
  elif [ "$rc" -eq 0 ]; then
    pass=$((pass+1)); printf 'PASS %s\n' "$name"
    local n; n=$(grep -c '^SKIP: ' "$log")
    if [ "$n" -gt 0 ]; then
      skipped=$((skipped+n)); grep '^SKIP: ' "$log" | sed 's/^/    /'
    fi
  else
    fail=$((fail+1)); failed+=("$name"); printf 'FAIL %s\n' "$name"; tail -40 "$log" | sed 's/^/    /'
  fi
  rm -f "$log"
}
for t in "$build"/tests/test_*; do
  [ -x "$t" ] || continue
  run "$(basename "$t")" "$t"
done
for r in "$build"/replay/fuzz_*; do
  [ -x "$r" ] || continue
  n=$(basename "$r"); n=${n#fuzz_}
  run "replay-$n" "$r" tests/fuzz/corpus/"$n"
done
if [ "$what" = all ]; then
  for s in tests/integration/*.sh; do
    [ -f "$s" ] || continue
    run "$(basename "$s" .sh)" env BUILD="$build" bash "$s"
  done
fi
[ ${#failed[@]} -gt 0 ] && echo "failed: ${failed[*]}"
echo "tests: $pass passed, $fail failed, $skipped skipped"
[ "$fail" -eq 0 ]
