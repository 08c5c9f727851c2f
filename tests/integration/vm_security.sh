#!/usr/bin/env bash
# The daemon against bad clients: a group-readable secret refused at start, a wrong secret
# refused, a replayed handshake refused, garbage and oversize frames and a silent client
# dropped, connections over the limit refused — and after each a real session still works.
. "$(dirname "$0")/vm_common.inc"
chmod 640 "$WORK/secret"
if timeout 10 "$BIN/murald" --foreground --bind 127.0.0.1 --port "$PORT_BASE" \
     --secret "$WORK/secret" --programs "$PROGS" 2> "$WORK/err"; then
  fail "murald started with a group-readable secret"
fi
grep -q 'readable by group' "$WORK/err" || fail "no reason given: $(cat "$WORK/err")"
chmod 600 "$WORK/secret"
start_daemon 127.0.0.1 --handshake-timeout 1 --max-sessions 3
port=$LAST_PORT
still_serves() { vmtest --n 3 ring > "$WORK/out" 2>&1 || { cat "$WORK/out"; fail "daemon stopped serving after $1"; }; }
# Wrong secret (launcher side): refused, the launcher exits with status 3.
(umask 077; echo "not-the-cluster-secret-0123456789" > "$WORK/wrong")
timeout 60 "$TBIN/mural-vmtest" --hosts "$WORK/hosts" --secret "$WORK/wrong" ring > "$WORK/out" 2>&1
rc=$?
[ "$rc" = 3 ] || { cat "$WORK/out"; fail "wrong secret: status $rc, want 3"; }
grep -q 'cluster secret' "$WORK/out" || fail "wrong secret: no reason"
grep -q 'handshake failed' "$WORK"/murald-*.log || fail "daemon did not log the failed handshake"
still_serves "a wrong secret"
for k in replay garbage oversize silent busy; do
  timeout 60 "$TBIN/mural-vmtest" --raw "$k" 127.0.0.1 "$port" "$WORK/secret" || fail "raw $k"
  no_leftovers /dev/null   # the bad clients' handlers are gone (else the limit could bite)
  still_serves "$k"
done
no_leftovers /dev/null
# Idle unauthenticated connections (finding 4): 40 held open against a daemon with 3 session
# slots and the default 5 s handshake timeout cannot keep a real client out.
start_daemon 127.0.0.1 --max-sessions 3
idle=()
for _ in $(seq 40); do
  exec {fd}<>"/dev/tcp/127.0.0.1/$LAST_PORT" && idle+=("$fd")
done
[ ${#idle[@]} = 40 ] || fail "could open only ${#idle[@]} idle connections"
sleep 0.3
sed -i "/:$LAST_PORT /!d" "$WORK/hosts"   # only the new daemon
t0=$(date +%s%N)
still_serves "40 idle connections"
echo "a real session got in past 40 idle connections in $((($(date +%s%N) - t0) / 1000000)) ms"
grep -q 'dropping unauthenticated' "$WORK/murald-$LAST_PORT.log" || fail "idle connections not dropped"
for fd in "${idle[@]}"; do exec {fd}>&-; done
no_leftovers /dev/null
echo "vm_security: ok"
