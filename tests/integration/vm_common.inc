# Shared helpers for the vm_*.sh integration tests (sourced, not run).  Every daemon is
# started with setsid in its own process group and recorded; the EXIT trap stops exactly
# those (SIGTERM, then SIGKILL to their groups) and removes the scratch directory.
set -u
BUILD=${BUILD:-build}
BIN=$(cd "$BUILD/bin" && pwd)
TBIN=$(cd "$BUILD/tests/tools" && pwd)   # test drivers (mural-vmtest), never installed
WORK=$(mktemp -d /tmp/mural-it.XXXXXX)
chmod 700 "$WORK"
# The daemons' program directory: the node program and the test driver, copied into the
# private scratch directory (the build tree keeps test drivers apart from installed programs).
PROGS=$WORK/progs
mkdir -p "$PROGS"
cp "$BUILD/libexec/mural/mural-node" "$TBIN/mural-vmtest" "$PROGS/"
NODEDIR=$(cd "$BUILD/libexec/mural" && pwd)   # murald's default program directory
DPIDS=()
fail() { echo "FAIL: $*" >&2; exit 1; }
cleanup() {
  local p
  for p in "${DPIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${DPIDS[@]}"; do
    for _ in $(seq 100); do kill -0 "$p" 2>/dev/null || break; sleep 0.05; done
    kill -KILL -- "-$p" 2>/dev/null || true
  done
  rm -rf "$WORK"
}
trap cleanup EXIT
(umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$WORK/secret")
# A base port from the pid, so parallel runs rarely collide; start_daemon retries on failure.
PORT_BASE=$((20000 + ($$ * 7) % 30000))

# start_daemon ADDR [murald options...]: starts one daemon; sets LAST_PORT and LAST_PID.
start_daemon() {
  local addr=$1; shift
  local try port pid
  for try in 1 2 3 4 5; do
    port=$PORT_BASE; PORT_BASE=$((PORT_BASE + 1))
    setsid "$BIN/murald" --foreground --bind "$addr" --port "$port" --secret "$WORK/secret" \
      ${PROGS:+--programs "$PROGS"} --log "$WORK/murald-$port.log" --log-level debug "$@" &
    pid=$!
    sleep 0.2
    if kill -0 "$pid" 2>/dev/null; then
      DPIDS+=("$pid"); LAST_PORT=$port; LAST_PID=$pid
      echo "$addr:$port slots=3" >> "$WORK/hosts"
      return 0
    fi
  done
  fail "could not start murald on $addr"
}

# no_leftovers PIDFILE: every pid listed must be gone and each daemon without children.
no_leftovers() {
  local p d left
  for _ in $(seq 100); do
    left=""
    if [ -f "$1" ]; then
      for p in $(cat "$1"); do kill -0 "$p" 2>/dev/null && left="$left $p"; done
    fi
    for d in "${DPIDS[@]}"; do
      left="$left$(ps -o pid= --ppid "$d" | tr '\n' ' ')"
    done
    [ -z "${left// /}" ] && return 0
    sleep 0.1
  done
  ps -o pid,ppid,pgid,stat,cmd -p "${left// /,}" >&2 || true
  fail "processes left after the session:$left"
}

vmtest() { timeout 240 "$TBIN/mural-vmtest" --hosts "$WORK/hosts" --secret "$WORK/secret" "$@"; }
