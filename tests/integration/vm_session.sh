#!/usr/bin/env bash
# Three daemons on 127.0.0.1/.2/.3, 8 tasks spread over them: ring pass (with forwarded
# stdout/stderr lines), all-to-all 1 MiB messages with checksums, barrier and broadcast in a
# group, refused spawns, a task spawning and killing its own children, a ring of 200 tasks;
# after each session no task or handler process is left.
. "$(dirname "$0")/vm_common.inc"
start_daemon 127.0.0.1
start_daemon 127.0.0.2
start_daemon 127.0.0.3
for t in ring alltoall group spawnbad tree; do
  vmtest --pids "$WORK/pids-$t" "$t" > "$WORK/out-$t" 2>&1 || { cat "$WORK/out-$t"; fail "$t"; }
  no_leftovers "$WORK/pids-$t"
  grep -v '^\[t' "$WORK/out-$t"
done
# Output forwarding: one stdout and one stderr line per task, prefixed with its tid.
n=$(grep -c '^\[t[0-9a-f]*\] ring ok index' "$WORK/out-ring")
e=$(grep -c '^\[t[0-9a-f]* err\] stderr line from index' "$WORK/out-ring")
[ "$n" = 8 ] && [ "$e" = 8 ] || { cat "$WORK/out-ring"; fail "forwarded $n stdout / $e stderr lines, want 8/8"; }
grep -q 'started mural-vmtest' "$WORK"/murald-*.log || fail "daemon logs do not show spawns"
# Scale (issue 14 item 8): 200 tasks in one ring over the three daemons, every one reporting
# and forwarding its lines, none left behind; more than the driver's 256 is refused.
vmtest --pids "$WORK/pids-200" --n 200 ring > "$WORK/out-200" 2>&1 || { tail -20 "$WORK/out-200"; fail "ring of 200"; }
no_leftovers "$WORK/pids-200"
grep -q '^ring: 200 tasks on 3 hosts' "$WORK/out-200" || { tail "$WORK/out-200"; fail "ring of 200: no summary"; }
n=$(grep -c '^\[t[0-9a-f]*\] ring ok index' "$WORK/out-200")
[ "$n" = 200 ] || fail "ring of 200: $n tasks reported"
[ "$(wc -l < "$WORK/pids-200")" = 200 ] || fail "ring of 200: pid file"
rc=0; vmtest --n 257 ring > "$WORK/out-257" 2>&1 || rc=$?
[ $rc = 2 ] && grep -q usage "$WORK/out-257" || fail "--n 257 not refused (rc $rc)"
grep -v '^\[t' "$WORK/out-200"
echo "vm_session: ok"
