#!/usr/bin/env bash
# Runs the unit-test drivers, replays the fuzz corpora and (for "all") the integration tests.
# Prints one closing line "tests: N passed, N failed".  Usage: run-tests.sh BUILD unit|all
set -u
build=${1:-build}; what=${2:-all}
pass=0; fail=0; failed=()
# Sanitizer builds: leaks inside Mesa are suppressed (tests/lsan.supp), ours are not.
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
run() { # name, command...
  local name=$1; shift
  local log; log=$(mktemp)
  if timeout 600 "$@" >"$log" 2>&1; then
    pass=$((pass+1)); printf 'PASS %s\n' "$name"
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
echo "tests: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
