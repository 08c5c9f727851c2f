#!/usr/bin/env bash
# Issue 11, findings 1 and 3, against the real scripts and murald: the run directory of
# scripts/local-cluster.sh is private and found by mural (also with $USER unset); a planted
# run directory is refused; murald follows no symlink for its secret, pidfile or log, does not
# hang on a FIFO secret, and `--stop` signals only a murald of ours; murald refuses an
# untrusted program directory and by default spawns from ../libexec/mural only.
. "$(dirname "$0")/vm_common.inc"
here=$(cd "$(dirname "$0")/../.." && pwd)
lc="$here/scripts/local-cluster.sh"
export MURAL_BIN=$BIN
SLEEPS=()
cleanup_files() {
  local p
  for p in "${SLEEPS[@]}"; do kill "$p" 2>/dev/null || true; done
  # only the cluster of this test: its own HOME, never the user's run directory
  (unset MURAL_RUN XDG_RUNTIME_DIR; HOME=$WORK/home bash "$lc" down > /dev/null 2>&1) || true
  cleanup
}
trap cleanup_files EXIT
base=$((47200 + ($$ % 40) * 2))

# --- the run directory: private, recorded, and where mural looks (USER unset) ---
mkdir -p "$WORK/home"
(
  unset USER MURAL_RUN XDG_RUNTIME_DIR
  export HOME=$WORK/home
  bash "$lc" up 2 --base-port "$base" > "$WORK/up.out" 2>&1 || { cat "$WORK/up.out"; exit 1; }
  run=$(cat "$HOME/.mural/rundir")
  [ -d "$run" ] && [ ! -L "$run" ] || { echo "no run directory recorded"; exit 1; }
  case "$run" in /tmp/mural-root|/tmp/mural-user|/tmp/mural-) echo "predictable $run"; exit 1;; esac
  [ "$(stat -c %a "$run")" = 700 ] || { echo "run directory mode $(stat -c %a "$run")"; exit 1; }
  [ "$(stat -c %a "$run/secret")" = 600 ] || { echo "secret mode"; exit 1; }
  "$BIN/mural" hosts > "$WORK/hosts.out" 2>&1 || { cat "$WORK/hosts.out"; echo "mural found no cluster"; exit 1; }
  [ "$(grep -c ' up$' "$WORK/hosts.out")" = 2 ] || { cat "$WORK/hosts.out"; echo "mural hosts"; exit 1; }
  bash "$lc" down > /dev/null || exit 1
  ls "$run"/murald-*.pid > /dev/null 2>&1 && { echo "pidfiles left"; exit 1; }
  rm -rf "$run"
  exit 0
) || fail "local-cluster.sh and mural disagree about the run directory"
echo "run directory private, recorded in ~/.mural/rundir and found by mural (USER unset)"

# --- a planted run directory is refused, and nothing in it is touched ---
echo "not a secret, but readable" > "$WORK/target"; chmod 644 "$WORK/target"
mkdir -m 755 "$WORK/planted"
ln -s "$WORK/target" "$WORK/planted/secret"
if [ "$(id -u)" = 0 ]; then chown 65534 "$WORK/planted"; chmod 700 "$WORK/planted"; else chmod 777 "$WORK/planted"; fi
if MURAL_RUN=$WORK/planted bash "$lc" up 1 --base-port "$base" > "$WORK/planted.out" 2>&1; then
  fail "local-cluster.sh used a planted run directory"
fi
grep -q refused "$WORK/planted.out" || fail "no reason given: $(cat "$WORK/planted.out")"
[ "$(stat -c %a "$WORK/target")" = 644 ] || fail "the secret symlink's target was chmod-ed"
ls "$WORK/planted"/murald-*.pid > /dev/null 2>&1 && fail "a daemon started in the planted directory"
# owned by us but open to others: refused too
mkdir -m 750 "$WORK/open"
MURAL_RUN=$WORK/open bash "$lc" up 1 --base-port "$base" > /dev/null 2>&1 && fail "group-accessible run directory used"
echo "planted and group-accessible run directories refused"

# --- murald opens nothing through a symlink, and no FIFO hangs it ---
md() { timeout 10 "$BIN/murald" --foreground --bind 127.0.0.1 --port "$base" "$@"; }
ln -s "$WORK/secret" "$WORK/secret-link"
md --secret "$WORK/secret-link" 2> "$WORK/err" && fail "murald used a symlinked secret"
grep -q 'symbolic link' "$WORK/err" || fail "symlinked secret: $(cat "$WORK/err")"
mkfifo -m 600 "$WORK/fifo"
t0=$(date +%s)
md --secret "$WORK/fifo" 2> "$WORK/err"; rc=$?
[ "$rc" = 2 ] || fail "FIFO secret: status $rc, expected 2 (bad input; 124 = hung)"
grep -q 'not a regular file' "$WORK/err" || fail "FIFO secret: $(cat "$WORK/err")"
cp "$WORK/target" "$WORK/victim"; chmod 644 "$WORK/victim"
ln -s "$WORK/victim" "$WORK/pid-link"
md --secret "$WORK/secret" --pidfile "$WORK/pid-link" 2> "$WORK/err" && fail "murald used a symlinked pidfile"
grep -q 'symbolic link' "$WORK/err" || fail "symlinked pidfile: $(cat "$WORK/err")"
ln -s "$WORK/victim" "$WORK/log-link"
md --secret "$WORK/secret" --log "$WORK/log-link" 2> "$WORK/err" && fail "murald used a symlinked log"
grep -q 'symbolic link' "$WORK/err" || fail "symlinked log: $(cat "$WORK/err")"
cmp -s "$WORK/target" "$WORK/victim" || fail "the symlink target was written"
echo "symlinked secret, pidfile and log refused; FIFO secret refused at once"

# --- murald --stop signals only a murald of ours ---
sleep 60 & SLEEPS+=($!)
echo "${SLEEPS[0]}" > "$WORK/planted.pid"
"$BIN/murald" --stop --pidfile "$WORK/planted.pid" 2> "$WORK/err" && fail "--stop accepted a pid that is not murald"
kill -0 "${SLEEPS[0]}" 2>/dev/null || fail "--stop signalled the process a planted pidfile named"
grep -q 'not murald' "$WORK/err" || fail "no reason given: $(cat "$WORK/err")"
echo 1 > "$WORK/one.pid"
"$BIN/murald" --stop --pidfile "$WORK/one.pid" 2> /dev/null && fail "--stop accepted pid 1"
start_daemon 127.0.0.1 --pidfile "$WORK/real.pid"
for _ in $(seq 50); do [ -s "$WORK/real.pid" ] && break; sleep 0.05; done
"$BIN/murald" --stop --pidfile "$WORK/real.pid" || fail "--stop refused our own murald"
echo "--stop refused a planted pid, stopped our murald"

# --- program directories (finding 3) ---
mkdir -m 777 "$WORK/open-progs"
md --secret "$WORK/secret" --programs "$WORK/open-progs" 2> "$WORK/err" && fail "murald served a world-writable program directory"
grep -q 'writable by group or others' "$WORK/err" || fail "open program directory: $(cat "$WORK/err")"
PROGS= start_daemon 127.0.0.1
grep -q "programs in $NODEDIR\$" "$WORK/murald-$LAST_PORT.log" ||
  fail "default program directory is not $NODEDIR: $(grep 'programs in' "$WORK/murald-$LAST_PORT.log")"
[ -e "$NODEDIR/murald" ] && fail "murald is in the node program directory"
# started through PATH from another directory: still next to the executable, not the cwd
mkdir -m 700 "$WORK/cwd"
(cd "$WORK/cwd" && PATH=$BIN:$PATH exec murald --foreground --bind 127.0.0.1 --port "$base" \
   --secret "$WORK/secret" --log "$WORK/path.log") &
pathpid=$!; DPIDS+=("$pathpid")
for _ in $(seq 50); do grep -q 'programs in' "$WORK/path.log" 2>/dev/null && break; sleep 0.05; done
grep -q "programs in $NODEDIR\$" "$WORK/path.log" ||
  fail "murald started through PATH serves $(sed -n 's/.*programs in //p' "$WORK/path.log")"
echo "untrusted program directory refused; default is $NODEDIR"

# --- make install: the user's programs in bin/, the node program alone in libexec/mural/ ---
# (an MPI=1 build, make test MPI=1, also installs mural-mpi: doc/mpi.md)
mpi_prog=""; [ "${MURAL_MPI:-}" = 1 ] && mpi_prog="mural-mpi "
make -s -C "$here" install BUILD="$BUILD" MPI="${MURAL_MPI:-}" DESTDIR="$WORK/dest" PREFIX=/opt/mural \
  > "$WORK/install.out" 2>&1 || { cat "$WORK/install.out"; fail "make install failed"; }
inst=$WORK/dest/opt/mural
[ "$(ls "$inst/bin" | tr '\n' ' ')" = "mural mural-imgdiff ${mpi_prog}mural-render murald " ] ||
  fail "bin/ holds: $(ls "$inst/bin" | tr '\n' ' ')"
[ "$(ls "$inst/libexec/mural" | tr '\n' ' ')" = "mural-node " ] ||
  fail "libexec/mural/ holds: $(ls "$inst/libexec/mural" | tr '\n' ' ')"
(cd / && exec "$inst/bin/murald" --foreground --bind 127.0.0.1 --port "$((base + 1))" --secret "$WORK/secret" \
   --log "$WORK/inst.log") &
DPIDS+=($!)
for _ in $(seq 50); do grep -q 'programs in' "$WORK/inst.log" 2>/dev/null && break; sleep 0.05; done
grep -q "programs in $inst/libexec/mural\$" "$WORK/inst.log" ||
  fail "installed murald serves $(sed -n 's/.*programs in //p' "$WORK/inst.log")"
echo "make install: $(ls "$inst/bin" | wc -l) programs in bin/, mural-node alone in libexec/mural/, the installed murald spawns from it"
echo "daemon_files: ok"
