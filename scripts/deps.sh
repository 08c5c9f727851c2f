#!/usr/bin/env bash
# Checks for what Mural builds and tests with; apt-installs what is missing when run as root,
# otherwise prints the exact apt command and fails.  Idempotent: does nothing when all is there.
#   zlib (zlib1g-dev), cmocka (libcmocka-dev), OSMesa (libosmesa6-dev, optional backend),
#   gnuplot (gnuplot-nox, charts), pkg-config, clang + libFuzzer (fuzz targets),
#   iproute2 (network-namespace testbed), openssh-server + openssh-client (mural up/down are
#   tested against an sshd the test starts itself on 127.0.0.1; the package's own service is
#   not used), man-db + groff-base (man -l checks the man pages), chromium and curl
#   (tests/integration/session_view.sh: the session's view page in a headless browser).  With MPI=1 in the
#   environment (make ... MPI=1 passes it) also Open MPI: libopenmpi-dev (mpicc, mpi.h) and openmpi-bin (mpirun), doc/mpi.md.
set -u
missing=()
# installed, or installed with its triggers still to run (man-db's, while apt installs anything)
have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -Eq 'install ok (installed|triggers-(pending|awaited))'; }
want=(zlib1g-dev libcmocka-dev libosmesa6-dev gnuplot-nox pkg-config clang libclang-rt-14-dev iproute2 procps
      openssh-server openssh-client man-db groff-base chromium curl)
[ "${MPI:-}" = 1 ] && want+=(libopenmpi-dev openmpi-bin)
for p in "${want[@]}"; do
  have_pkg "$p" || missing+=("$p")
done
if command -v gnuplot >/dev/null 2>&1; then
  # any gnuplot will do
  missing=("${missing[@]/gnuplot-nox}")
fi
list=()
for p in "${missing[@]}"; do [ -n "$p" ] && list+=("$p"); done
[ ${#list[@]} -eq 0 ] && exit 0
cmd="apt-get install -y --no-install-recommends ${list[*]}"
if [ "$(id -u)" != 0 ]; then
  echo "deps.sh: missing packages: ${list[*]}" >&2
  echo "deps.sh: run as root:  apt-get update && $cmd" >&2
  exit 1
fi
echo "deps.sh: installing ${list[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! apt-get install -y -q --no-install-recommends "${list[@]}" >/tmp/mural-deps.log 2>&1; then
  apt-get update -q >>/tmp/mural-deps.log 2>&1
  apt-get install -y -q --no-install-recommends "${list[@]}" >>/tmp/mural-deps.log 2>&1 || {
    echo "deps.sh: apt-get failed, see /tmp/mural-deps.log" >&2; tail -20 /tmp/mural-deps.log >&2; exit 1; }
fi
