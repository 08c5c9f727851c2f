#!/usr/bin/env bash
# `mural hosts` lists the daemons of a hostfile; `mural halt` stops them all; a wrong secret
# cannot halt anything.
. "$(dirname "$0")/vm_common.inc"
for a in 127.0.0.1 127.0.0.2; do start_daemon "$a"; done
out=$("$BIN/mural" hosts --hostfile "$WORK/hosts" --secret "$WORK/secret") || fail "mural hosts failed"
echo "$out" | grep -q "2 hosts, 6 slots" || fail "mural hosts said: $out"
(umask 077; echo wrong-secret-wrong-secret-wrong > "$WORK/bad")
if "$BIN/mural" halt --hostfile "$WORK/hosts" --secret "$WORK/bad" 2>/dev/null; then
  fail "mural halt with a wrong secret succeeded"
fi
for p in "${DPIDS[@]}"; do kill -0 "$p" || fail "daemon $p died from a bad halt"; done
"$BIN/mural" halt --hostfile "$WORK/hosts" --secret "$WORK/secret" || fail "mural halt failed"
for p in "${DPIDS[@]}"; do
  for _ in $(seq 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.05; done
  kill -0 "$p" 2>/dev/null && fail "daemon $p still running after mural halt"
done
echo "halt: ok"
