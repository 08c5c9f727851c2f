#!/usr/bin/env bash
# Starts or stops N murald daemons on 127.0.0.1 for development and tests.
#   local-cluster.sh up N [--base-port P] [--bin DIR] [--programs DIR]
#   local-cluster.sh down
# State lives in ${MURAL_RUN:-/tmp/mural-$USER}: secret (mode 0600, generated), hosts (the
# hostfile: 127.0.0.1:P slots=2 per daemon), murald-K.pid and murald-K.log.  `down` stops only
# the daemons whose pidfiles are there (murald --stop, which kills their sessions too).
set -eu
run=${MURAL_RUN:-/tmp/mural-${USER:-$(id -un)}}
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${MURAL_BIN:-$here/build/bin}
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
  progs=${progs:-$bin}
  mkdir -p "$run"; chmod 700 "$run"
  if [ ! -f "$run/secret" ]; then
    (umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$run/secret")
  fi
  chmod 600 "$run/secret"
  : > "$run/hosts"
  for k in $(seq 0 $((n - 1))); do
    port=$((base + k))
    "$bin/murald" --port "$port" --bind 127.0.0.1 --secret "$run/secret" --programs "$progs" \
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
