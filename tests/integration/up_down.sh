#!/usr/bin/env bash
# mural up / mural down over ssh, against an sshd of the test's own on 127.0.0.1 (its own
# config, host key, authorized key and port; never the system's sshd): up starts a murald per
# port of the hostfile (report: started, then already running; a host ssh cannot reach
# failed, with ssh's reason, exit 1), `mural hosts` sees them, a frame renders across them
# bit-identical to mural-render, down stops exactly those (a pidfile naming another process is
# removed, that process untouched), `mural hosts` then sees none.  The secret never appears in
# any process's command line or environment (sampled while up runs, and after) and lands in
# the remote run directory with mode 0600; a run directory open to others is refused.
set -u
BUILD=${BUILD:-build}
BIN=$(cd "$BUILD/bin" && pwd)
PREFIX=$(cd "$BUILD" && pwd)
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
# usage errors first (no ssh needed): exit 2 and the reason
expect2() { # what-to-find, args...
  local want=$1 out rc=0; shift
  out=$("$BIN/mural" "$@" 2>&1) || rc=$?
  [ "$rc" = 2 ] || fail "mural $* exited $rc, expected 2: $out"
  echo "$out" | grep -q -- "$want" || fail "mural $*: no '$want' in: $out"
}
E=$(mktemp -d /tmp/mural-updown-e.XXXXXX)
printf '127.0.0.1:7\n' > "$E/hosts"
(umask 022; echo 0123456789abcdef0123456789abcdef > "$E/open-secret")
printf -- '-oProxyCommand=x\n' > "$E/dash-hosts"
(umask 077; echo 0123456789abcdef0123456789abcdef > "$E/secret")
expect2 "usage: mural up HOSTFILE" up
expect2 "$E/none" up "$E/none" --secret "$E/secret"
expect2 "chmod 600" up "$E/hosts" --secret "$E/open-secret"
expect2 "unknown option --frob" up "$E/hosts" --frob 1
expect2 "bad value for --timeout" down "$E/hosts" --timeout 0
expect2 "starts with '-'" up "$E/dash-hosts" --secret "$E/secret"
rm -rf "$E"
T0=$(( $(date +%s%N) / 1000000 ))
SSHD=/usr/sbin/sshd
[ -x "$SSHD" ] || skip "no $SSHD (Debian's openssh-server; scripts/deps.sh installs it)"
command -v ssh >/dev/null && command -v ssh-keygen >/dev/null || skip "no ssh / ssh-keygen"
if [ ! -d /run/sshd ]; then   # sshd's compiled-in privilege-separation directory
  [ "$(id -u)" = 0 ] || skip "sshd needs /run/sshd, which is missing, and we are not root"
  mkdir -p -m 755 /run/sshd || skip "cannot make /run/sshd"
fi
WORK=$(mktemp -d /tmp/mural-updown.XXXXXX)
chmod 700 "$WORK"
RRUN=$WORK/remote-run   # the run directory on the "remote" side
SSHD_PID="" SAMPLER=""
cleanup() {
  [ -n "$SAMPLER" ] && kill "$SAMPLER" 2>/dev/null
  for p in "$RRUN"/murald-*.pid; do
    [ -f "$p" ] && "$BIN/murald" --stop --pidfile "$p" >/dev/null 2>&1
  done
  if [ -n "$SSHD_PID" ]; then
    kill "$SSHD_PID" 2>/dev/null
    for _ in $(seq 50); do kill -0 "$SSHD_PID" 2>/dev/null || break; sleep 0.05; done
    kill -KILL "$SSHD_PID" 2>/dev/null
  fi
  rm -rf "$WORK"
}
trap cleanup EXIT

ssh-keygen -q -t ed25519 -N '' -C mural-test-host -f "$WORK/hostkey" || skip "ssh-keygen failed"
ssh-keygen -q -t ed25519 -N '' -C mural-test-user -f "$WORK/userkey" || skip "ssh-keygen failed"
cp "$WORK/userkey.pub" "$WORK/authorized_keys"
base=$((20000 + ($$ * 11) % 30000))
for try in 1 2 3 4 5; do
  SP=$((base + 10 * try))
  cat > "$WORK/sshd_config" <<EOF
Port $SP
ListenAddress 127.0.0.1
HostKey $WORK/hostkey
AuthorizedKeysFile $WORK/authorized_keys
PidFile $WORK/sshd.pid
# the test's files live under /tmp (mode 1777), which StrictModes refuses
StrictModes no
UsePAM no
PasswordAuthentication no
KbdInteractiveAuthentication no
PermitRootLogin prohibit-password
AllowUsers $(id -un)
EOF
  "$SSHD" -D -e -f "$WORK/sshd_config" 2> "$WORK/sshd.log" &
  SSHD_PID=$!
  for _ in $(seq 200); do   # up to 10 s: a loaded machine
    grep -q "Server listening" "$WORK/sshd.log" && break
    kill -0 "$SSHD_PID" 2>/dev/null || break
    sleep 0.05
  done
  grep -q "Server listening" "$WORK/sshd.log" && break
  kill "$SSHD_PID" 2>/dev/null; wait "$SSHD_PID" 2>/dev/null; SSHD_PID=""
done
[ -n "$SSHD_PID" ] || skip "sshd did not start: $(tail -n1 "$WORK/sshd.log")"
echo "[127.0.0.1]:$SP $(cat "$WORK/hostkey.pub")" > "$WORK/known_hosts"
SSH="ssh -T -F none -o BatchMode=yes -o StrictHostKeyChecking=yes -o UserKnownHostsFile=$WORK/known_hosts -o LogLevel=ERROR -p $SP -i $WORK/userkey"
$SSH 127.0.0.1 true 2> "$WORK/ssh.err" || skip "cannot log in to the test's sshd: $(tail -n1 "$WORK/ssh.err")"

(umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$WORK/secret")
SECRET=$(cat "$WORK/secret")
P1=$((SP + 1)) P2=$((SP + 2)) P3=$((SP + 3))
printf '127.0.0.1:%d slots=2\n127.0.0.1:%d slots=2\n' "$P1" "$P2" > "$WORK/hosts"
UPOPTS=(--ssh "$SSH" --prefix "$PREFIX" --run-dir "$RRUN")
M() { timeout 60 "$BIN/mural" "$@"; }

# sample every process's argv and environment while up runs (bounded: at most 20 s)
sample() {
  for _ in $(seq 400); do
    [ -e "$WORK/stop-sampling" ] && break
    ps -eo pid,args >> "$WORK/ps.txt" 2>/dev/null
    cat /proc/[0-9]*/cmdline /proc/[0-9]*/environ 2>/dev/null | tr '\0' ' ' >> "$WORK/proc.txt"
    echo >> "$WORK/proc.txt"
    sleep 0.02
  done
}
echo "[$(( $(date +%s%N) / 1000000 - T0 )) ms] up"
sample & SAMPLER=$!
out=$(M up "$WORK/hosts" "${UPOPTS[@]}" --bind 127.0.0.1 --secret "$WORK/secret" 2>&1) ||
  fail "mural up failed: $out"
touch "$WORK/stop-sampling"; wait "$SAMPLER"; SAMPLER=""
echo "$out"
for p in $P1 $P2; do
  echo "$out" | grep -q "^127.0.0.1:$p started (pid [0-9]*, log $RRUN/murald-$(uname -n)-$p.log)$" ||
    fail "no 'started' for port $p: $out"
done
echo "$out" | grep -q "2 of 2 daemons running (2 started, 0 already running, 0 failed)" || fail "summary: $out"
[ "$(stat -c %a "$RRUN")" = 700 ] || fail "remote run directory has mode $(stat -c %a "$RRUN")"
[ "$(stat -c %a "$RRUN/secret")" = 600 ] || fail "remote secret has mode $(stat -c %a "$RRUN/secret")"
[ "$(cat "$RRUN/secret")" = "$SECRET" ] || fail "the remote secret differs from ours"
cat /proc/[0-9]*/cmdline /proc/[0-9]*/environ 2>/dev/null | tr '\0' ' ' >> "$WORK/proc.txt"
[ -s "$WORK/ps.txt" ] && [ -s "$WORK/proc.txt" ] || fail "the process sampler saw nothing"
grep -q "murald --port $P1" "$WORK/ps.txt" "$WORK/proc.txt" || fail "the sampler never saw the murald it must check"
grep -qF "$SECRET" "$WORK/ps.txt" "$WORK/proc.txt" && fail "the secret appeared in a command line or environment"
echo "secret: not in $(wc -l < "$WORK/ps.txt") ps lines nor $(grep -c '^ *PID ' "$WORK/ps.txt") passes over every /proc/*/cmdline and environ"

echo "[$(( $(date +%s%N) / 1000000 - T0 )) ms] hosts"
out=$(M hosts --hostfile "$WORK/hosts" --secret "$WORK/secret") || fail "mural hosts failed: $out"
echo "$out" | grep -q "2 of 2 hosts up, 4 slots" || fail "mural hosts said: $out"

out=$(M up "$WORK/hosts" "${UPOPTS[@]}" --bind 127.0.0.1 --secret "$WORK/secret" 2>&1) || fail "second up: $out"
echo "$out" | grep -q "^127.0.0.1:$P1 already running (pid" || fail "second up: $out"
echo "$out" | grep -q "0 started, 2 already running, 0 failed" || fail "second up: $out"

echo "[$(( $(date +%s%N) / 1000000 - T0 )) ms] unreachable"
# a host ssh cannot reach: failed with ssh's reason; a port taken (the sshd's): failed with
# murald's; the others already running; exit 1
cp "$WORK/hosts" "$WORK/hosts3"; printf '127.0.0.3:%d\n127.0.0.1:%d\n' "$P3" "$SP" >> "$WORK/hosts3"
out=$(M up "$WORK/hosts3" "${UPOPTS[@]}" --bind 127.0.0.1 --secret "$WORK/secret" 2>&1) &&
  fail "up with an unreachable host exited 0: $out"
echo "$out" | grep -q "^127.0.0.3:$P3 failed (.*refused" || fail "no reason for the unreachable host: $out"
echo "$out" | grep -q "^127.0.0.1:$SP failed (murald: .*in use" || fail "no murald reason for a taken port: $out"
echo "$out" | grep -q "2 of 4 daemons running (0 started, 2 already running, 2 failed)" ||
  fail "up with an unreachable host: $out"

echo "[$(( $(date +%s%N) / 1000000 - T0 )) ms] render"
M render mesh --hostfile "$WORK/hosts" --secret "$WORK/secret" --quiet -o "$WORK/f%04d.png" \
  --frames 0:1 > "$WORK/render.log" 2>&1 || { cat "$WORK/render.log"; fail "mural render failed"; }
"$BIN/mural-render" mesh -o "$WORK/ref.png" > /dev/null || fail "mural-render failed"
"$BIN/mural-imgdiff" "$WORK/f0000.png" "$WORK/ref.png" || fail "the frame differs from mural-render's"

echo "[$(( $(date +%s%N) / 1000000 - T0 )) ms] down"
# a pidfile naming a process that is no murald (our sshd): removed, the process untouched
printf '127.0.0.1:%d\n' "$P3" >> "$WORK/hosts"
echo "$SSHD_PID" > "$RRUN/murald-$(uname -n)-$P3.pid"
pids=$(cat "$RRUN"/murald-*-"$P1".pid "$RRUN"/murald-*-"$P2".pid)
out=$(MURAL_HOSTS=$WORK/hosts M down "${UPOPTS[@]}" 2>&1) || fail "mural down failed: $out"
echo "$out"
for p in $P1 $P2; do
  echo "$out" | grep -q "^127.0.0.1:$p stopped (pid [0-9]*)$" || fail "no 'stopped' for port $p: $out"
done
echo "$out" | grep -q "^127.0.0.1:$P3 not running (stale pidfile removed" || fail "forged pidfile: $out"
kill -0 "$SSHD_PID" || fail "mural down signalled the process of a forged pidfile"
[ -e "$RRUN/murald-$(uname -n)-$P3.pid" ] && fail "the stale pidfile is still there"
for p in $pids; do kill -0 "$p" 2>/dev/null && fail "murald $p still runs after mural down"; done
if out=$(M hosts --hostfile "$WORK/hosts" --secret "$WORK/secret" 2>&1); then
  echo "$out" | grep -q "0 of 3 hosts up" || fail "mural hosts after down said: $out"
fi
echo "$out" | grep -q "127.0.0.1:$P1.*\(down\|refused\)" || fail "mural hosts after down: $out"
out=$(M down "$WORK/hosts" "${UPOPTS[@]}" 2>&1) || fail "second down failed: $out"
echo "$out" | grep -q "^127.0.0.1:$P1 not running (no pidfile" || fail "second down: $out"

echo "[$(( $(date +%s%N) / 1000000 - T0 )) ms] refusal"
# a remote run directory open to others is refused, not repaired
chmod 755 "$RRUN"
out=$(M up "$WORK/hosts" "${UPOPTS[@]}" --bind 127.0.0.1 --secret "$WORK/secret" 2>&1) &&
  fail "up into an open run directory exited 0: $out"
echo "$out" | grep -q "^127.0.0.1:$P1 failed (run directory .* gives group or others access: refused)" ||
  fail "open run directory: $out"
[ "$(stat -c %a "$RRUN")" = 755 ] || fail "the run directory was repaired"
ls "$RRUN"/murald-*.pid >/dev/null 2>&1 && fail "a daemon started in a refused run directory"
chmod 700 "$RRUN"
echo "up_down: ok"
