#!/usr/bin/env bash
# TCP framing through the task layer (issue 14 item 2; doc/stability.md):
# - every byte between a launcher and its daemon relayed one byte per write (mural-vmtest
#   --dribble, 50 us apart, no Nagle): both frame parsers (the task library's and the daemon
#   session's) see frames arrive a byte at a time, and a ring and a group test still pass;
# - a task SIGKILLed in the middle of a 64 MiB vm_sendv (its receiver not reading, so the
#   sender is stuck part way): the receiver gets MURAL_EPEER and never a partial message.
. "$(dirname "$0")/vm_common.inc"
start_daemon 127.0.0.1
start_daemon 127.0.0.2
vmtest --pids "$WORK/pids-kill" killsend > "$WORK/out-kill" 2>&1 || { cat "$WORK/out-kill"; fail "killsend"; }
grep -q "receiver got EPEER and no message" "$WORK/out-kill" || { cat "$WORK/out-kill"; fail "killsend: no verdict"; }
no_leftovers "$WORK/pids-kill"
grep -v '^\[t' "$WORK/out-kill"
dport=$(head -1 "$WORK/hosts" | sed 's/.*:\([0-9]*\) .*/\1/')
"$TBIN/mural-vmtest" --dribble 127.0.0.1 "$dport" > "$WORK/drib.out" 2> "$WORK/drib.err" &
DRIB=$!
trap 'kill "$DRIB" 2>/dev/null; cleanup' EXIT
for _ in $(seq 100); do grep -q '^port' "$WORK/drib.out" && break; sleep 0.05; done
pport=$(sed -n 's/^port //p' "$WORK/drib.out")
[ -n "$pport" ] || fail "dribble proxy did not start"
echo "127.0.0.1:$pport slots=3" > "$WORK/hosts-drib"
for t in ring group; do
  timeout 120 "$TBIN/mural-vmtest" --hosts "$WORK/hosts-drib" --secret "$WORK/secret" \
    --pids "$WORK/pids-d$t" --n 3 "$t" > "$WORK/out-d$t" 2>&1 || { cat "$WORK/out-d$t"; fail "$t through the byte-by-byte proxy"; }
  no_leftovers "$WORK/pids-d$t"
  grep -v '^\[t' "$WORK/out-d$t"
done
n=$(sed -n 's/.* \([0-9]*\) bytes relayed.*/\1/p' "$WORK/drib.err" | tail -1)
[ -n "$n" ] && [ "$n" -gt 500 ] || { cat "$WORK/drib.err"; fail "the proxy relayed too little ($n bytes)"; }
echo "byte-by-byte: ring and group over a daemon link fed 1 byte per write ($n bytes relayed)"
echo "vm_framing: ok"
