#!/usr/bin/env bash
# `mural hosts` lists the daemons of a hostfile, up and down (with why); `mural halt` stops
# the live ones even when a host of the hostfile is down; a wrong secret cannot halt anything.
. "$(dirname "$0")/vm_common.inc"
for a in 127.0.0.1 127.0.0.2; do start_daemon "$a"; done
out=$("$BIN/mural" hosts --hostfile "$WORK/hosts" --secret "$WORK/secret") || fail "mural hosts failed"
echo "$out" | grep -q "2 of 2 hosts up, 6 slots" || fail "mural hosts said: $out"
# a third host nobody listens on: listed as down with the reason, the others still up
dead=$((PORT_BASE + 50))
cp "$WORK/hosts" "$WORK/hosts3"; echo "127.0.0.3:$dead slots=2" >> "$WORK/hosts3"
out=$("$BIN/mural" hosts --hostfile "$WORK/hosts3" --secret "$WORK/secret") || fail "mural hosts with one down failed"
echo "$out" | grep -q "2 of 3 hosts up, 6 slots" || fail "mural hosts (one down) said: $out"
echo "$out" | grep -q "127.0.0.3:$dead slots=2 down (.*refused" || fail "no reason for the down host: $out"
(umask 077; echo wrong-secret-wrong-secret-wrong > "$WORK/bad")
if "$BIN/mural" halt --hostfile "$WORK/hosts" --secret "$WORK/bad" 2>/dev/null; then
  fail "mural halt with a wrong secret succeeded"
fi
for p in "${DPIDS[@]}"; do kill -0 "$p" || fail "daemon $p died from a bad halt"; done
out=$("$BIN/mural" halt --hostfile "$WORK/hosts3" --secret "$WORK/secret") || fail "mural halt failed"
echo "$out" | grep -q "asked 2 daemons to stop (2 of 3 hosts were up)" || fail "mural halt said: $out"
for p in "${DPIDS[@]}"; do
  for _ in $(seq 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.05; done
  kill -0 "$p" 2>/dev/null && fail "daemon $p still running after mural halt"
done
echo "halt: ok"
