#!/usr/bin/env bash
# kill -9 of a task: the launcher gets a notify (signal 9), a task blocked receiving from it
# gets MURAL_EPEER and its own notify.  Then a launcher that leaves with tasks still running:
# their daemons kill them all.  Finally SIGTERM ends a daemon with a live session and the
# launcher is told the host and its tasks are gone.
. "$(dirname "$0")/vm_common.inc"
start_daemon 127.0.0.1
start_daemon 127.0.0.2
vmtest --pids "$WORK/pids-notify" notify > "$WORK/out" 2>&1 || { cat "$WORK/out"; fail notify; }
no_leftovers "$WORK/pids-notify"
vmtest --pids "$WORK/pids-linger" --n 6 linger > "$WORK/out" 2>&1 || { cat "$WORK/out"; fail linger; }
[ "$(wc -l < "$WORK/pids-linger")" = 6 ] || fail "linger: not all sleepers reported"
no_leftovers "$WORK/pids-linger"
# SIGTERM to a daemon while a session runs: it kills the session's tasks there and exits,
# and the launcher, still running, is told that host 0 is lost and that exactly the tasks on
# it died (mural-vmtest stophost checks that and exits 0 only then).
"$BIN/murald" --stop --pidfile /dev/null 2>/dev/null && fail "--stop accepted a bad pidfile"
vmtest --pids "$WORK/pids-stop" --n 6 stophost > "$WORK/stop.out" 2>&1 &
lpid=$!
for _ in $(seq 300); do grep -q "sleepers running" "$WORK/stop.out" && break; sleep 0.1; done
grep -q "sleepers running" "$WORK/stop.out" || { cat "$WORK/stop.out"; fail "stophost: sleepers not running"; }
kill -TERM "${DPIDS[0]}"
for _ in $(seq 100); do kill -0 "${DPIDS[0]}" 2>/dev/null || break; sleep 0.1; done
kill -0 "${DPIDS[0]}" 2>/dev/null && fail "daemon ignored SIGTERM"
wait "$lpid" || { cat "$WORK/stop.out"; fail "stophost: the launcher did not handle the stopped daemon"; }
grep -q "host 0 lost" "$WORK/stop.out" || { cat "$WORK/stop.out"; fail "stophost: no host-lost report"; }
no_leftovers "$WORK/pids-stop"
echo "vm_notify: ok"
