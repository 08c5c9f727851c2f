#!/usr/bin/env bash
# Starts or stops N murald daemons on 127.0.0.1 for development and tests.
#   local-cluster.sh up N [--base-port P] [--bin DIR] [--programs DIR]
#   local-cluster.sh down
# State lives in the private run directory (scripts/rundir.sh: $MURAL_RUN, else
# $XDG_RUNTIME_DIR/mural, else a mktemp -d directory recorded in ~/.mural/rundir; an existing
# one not owned by us or open to group or others is refused): secret (mode 0600, generated),
# hosts (the hostfile: 127.0.0.1:P slots=2 per daemon), murald-K.pid and murald-K.log.
# `down` stops only the daemons whose pidfiles are there (murald --stop, which checks that the
# pid is a murald of ours before signalling it, and kills their sessions too).
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
. "$here/scripts/rundir.sh"
bin=$(mural_bindir "$here")
cmd=${1:-}; shift || true
case "$cmd" in
up)
  n=${1:?usage: local-cluster.sh up N [--base-port P]}; shift
  base=7421; progs=""
  while [ $# -gt 0 ]; do
    case "$1" in
      --base-port) base=$2; shift 2;;
      --bin) bin=$2; shift 2;;
      --programs) progs=$2; shift 2;;
      *) echo "unknown option $1" >&2; exit 2;;
    esac
  done
  run=$(mural_rundir create) || exit 1
  for f in secret hosts; do
    if [ -L "$run/$f" ] || { [ -e "$run/$f" ] && [ ! -f "$run/$f" ]; }; then
      echo "$run/$f is not a regular file: refused" >&2; exit 1
    fi
  done
  if [ ! -f "$run/secret" ]; then
    (umask 077; set -o noclobber; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$run/secret")
  fi
  # no chmod: murald refuses a secret open to group or others, or not ours, and says so
  (umask 077; : > "$run/hosts")
  # murald's default program directory is ../libexec/mural next to it; --programs overrides
  popt=(); [ -n "$progs" ] && popt=(--programs "$progs")
  for k in $(seq 0 $((n - 1))); do
    port=$((base + k))
    "$bin/murald" --port "$port" --bind 127.0.0.1 --secret "$run/secret" ${popt[@]+"${popt[@]}"} \
      --pidfile "$run/murald-$k.pid" --log "$run/murald-$k.log"
    echo "127.0.0.1:$port slots=2" >> "$run/hosts"
  done
  # daemonized: wait until every pidfile exists
  for k in $(seq 0 $((n - 1))); do
    for _ in $(seq 100); do [ -s "$run/murald-$k.pid" ] && break; sleep 0.05; done
  done
  echo "$n daemons up; hostfile $run/hosts, secret $run/secret"
  ;;
down)
  run=$(mural_rundir) || exit 1
  for p in "$run"/murald-*.pid; do
    [ -f "$p" ] || continue
    "$bin/murald" --stop --pidfile "$p" || true
    rm -f "$p"
  done
  echo "daemons stopped"
  ;;
*)
  echo "usage: local-cluster.sh up N [--base-port P] [--bin DIR] [--programs DIR] | down" >&2
  exit 2;;
esac
