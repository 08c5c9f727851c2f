#!/usr/bin/env bash
# kill -9 of a task: the launcher gets a notify (signal 9), a task blocked receiving from it
# gets MURAL_EPEER and its own notify.  Then a launcher that leaves with tasks still running:
# their daemons kill them all.  Finally `murald --stop` ends a daemon with a live session.
. "$(dirname "$0")/vm_common.inc"
start_daemon 127.0.0.1
start_daemon 127.0.0.2
vmtest --pids "$WORK/pids-notify" notify > "$WORK/out" 2>&1 || { cat "$WORK/out"; fail notify; }
no_leftovers "$WORK/pids-notify"
vmtest --pids "$WORK/pids-linger" --n 6 linger > "$WORK/out" 2>&1 || { cat "$WORK/out"; fail linger; }
[ "$(wc -l < "$WORK/pids-linger")" = 6 ] || fail "linger: not all sleepers reported"
no_leftovers "$WORK/pids-linger"
# SIGTERM to a daemon while a session runs: it kills the session and exits.
vmtest --pids "$WORK/pids-stop" --n 4 linger > /dev/null 2>&1 &
lpid=$!
# (the launcher exits by itself; stop the first daemon right away, the session may be live)
"$BIN/murald" --stop --pidfile /dev/null 2>/dev/null && fail "--stop accepted a bad pidfile"
kill -TERM "${DPIDS[0]}"
for _ in $(seq 100); do kill -0 "${DPIDS[0]}" 2>/dev/null || break; sleep 0.1; done
kill -0 "${DPIDS[0]}" 2>/dev/null && fail "daemon ignored SIGTERM"
wait "$lpid" || true
no_leftovers "$WORK/pids-stop"
echo "vm_notify: ok"
