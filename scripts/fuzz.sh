#!/usr/bin/env bash
# Runs every libFuzzer target in BUILD/fuzz for SECONDS each, starting from a scratch copy of
# tests/fuzz/corpus/NAME.  Fails if any target finds a crash or sanitizer report.
set -u
build=${1:-build-fuzz}; secs=${2:-30}
rc=0
for f in "$build"/fuzz/fuzz_*; do
  [ -x "$f" ] || continue
  n=$(basename "$f"); n=${n#fuzz_}
  work=$(mktemp -d); mkdir -p "$work/corpus"
  cp -r tests/fuzz/corpus/"$n"/. "$work/corpus/" 2>/dev/null || true
  echo "fuzz $n: ${secs}s"
  if ! (cd "$work" && "$OLDPWD/$f" -max_total_time="$secs" -max_len=65536 -rss_limit_mb=2048 \
         -print_final_stats=0 corpus >log 2>&1); then
    echo "fuzz $n: FAILED (artifacts and log in $work)"; tail -30 "$work/log"; rc=1
  else
    grep -E '^Done|#[0-9]+.*DONE' "$work/log" | tail -1; rm -rf "$work"
  fi
done
exit $rc
