#!/usr/bin/env bash
# make install into a temporary prefix (and with DESTDIR): exactly the documented layout
# (doc/install.md), every man page renders under `man --warnings` without a warning, every
# long option a program's --help prints is documented in the OPTIONS section of its man page
# and every option documented there is printed by --help (a missing one fails with its
# name), and the installed programs work from the prefix alone: mural-render on a built-in
# scene and on an installed example scene (its data found), and the installed
# local-cluster.sh starting the installed murald (which serves PREFIX/libexec/mural) for the
# installed mural to render a frame, all bit-identical to the build tree's mural-render.
set -u
BUILD=${BUILD:-build}
SRC=$(pwd)
BBIN=$(cd "$BUILD/bin" && pwd)
T=$(mktemp -d /tmp/mural-install.XXXXXX)
chmod 700 "$T"
P=$T/prefix
fail() { echo "FAIL: $*" >&2; exit 1; }
cleanup() {
  [ -x "$P/share/mural/scripts/local-cluster.sh" ] && [ -d "$T/run" ] &&
    MURAL_RUN=$T/run "$P/share/mural/scripts/local-cluster.sh" down >/dev/null 2>&1
  rm -rf "$T"
}
trap cleanup EXIT
mk() { env -u MAKEFLAGS -u MAKELEVEL -u MFLAGS make --no-print-directory -s BUILD="$BUILD" MPI="${MURAL_MPI:-}" "$@"; }
mk install PREFIX="$P" > "$T/make.log" 2>&1 || { cat "$T/make.log"; fail "make install failed"; }
mk install PREFIX=/opt/mural DESTDIR="$T/stage" > "$T/make2.log" 2>&1 || { cat "$T/make2.log"; fail "make install DESTDIR= failed"; }

# --- the layout, exactly
progs="murald mural mural-render mural-imgdiff"
[ "${MURAL_MPI:-}" = 1 ] && progs="$progs mural-mpi"   # an MPI=1 build (make test MPI=1)
man1=$(for p in $progs; do echo "$p.1"; done)
man5="mural-scene.5 mural-hostfile.5"
{
  for d in bin libexec libexec/mural share share/man share/man/man1 share/man/man5 share/mural \
           share/mural/scenes share/mural/data share/mural/scripts share/doc share/doc/mural; do
    echo "d 755 $d"
  done
  for p in $progs; do echo "f 755 bin/$p"; done
  echo "f 755 libexec/mural/mural-node"
  for m in $man1; do echo "f 644 share/man/man1/$m"; done
  for m in $man5; do echo "f 644 share/man/man5/$m"; done
  for s in scenes/*.scene; do echo "f 644 share/mural/$s"; done
  for f in README.md bunny.ply liver.nhdr cgal_liver_labels_438x353x165_uint8.raw.gz; do
    echo "f 644 share/mural/data/$f"
  done
  echo "f 755 share/mural/scripts/local-cluster.sh"
  echo "f 755 share/mural/scripts/render-orbit.sh"
  echo "f 644 share/mural/scripts/rundir.sh"
  echo "f 644 share/doc/mural/README.md"
  for f in doc/*.md; do echo "f 644 share/doc/mural/${f#doc/}"; done
} | sort -k3 > "$T/want"
layout() { (cd "$1" && find . -mindepth 1 -printf '%y %m %P\n' | sort -k3); }
layout "$P" > "$T/got"
diff "$T/want" "$T/got" > "$T/layout.diff" || { cat "$T/layout.diff"; fail "installed layout differs from the documented one (< wanted, > installed)"; }
layout "$T/stage/opt/mural" > "$T/got2"
diff "$T/want" "$T/got2" > /dev/null || fail "the DESTDIR install differs from the PREFIX install"
for s in "$P"/share/mural/scenes/*.scene; do
  grep -q 'tests/data' "$s" && fail "$s still names tests/data"
done
echo "layout: $(wc -l < "$T/got") entries as documented"

# --- man pages: render without warnings; --help and OPTIONS agree
command -v man >/dev/null || fail "no man (scripts/deps.sh installs man-db)"
for m in $man1; do pages="${pages:-} $P/share/man/man1/$m"; done
for m in $man5; do pages="$pages $P/share/man/man5/$m"; done
for pg in $pages; do
  w=$(MANWIDTH=80 man --warnings -l "$pg" 2>&1 >/dev/null)
  [ -z "$w" ] || fail "$(basename "$pg"): man --warnings says: $w"
  MANWIDTH=80 man -l "$pg" 2>/dev/null | col -b > "$T/page.txt"
  grep -q '^NAME' "$T/page.txt" && grep -q '^SEE ALSO' "$T/page.txt" || fail "$(basename "$pg") renders without NAME or SEE ALSO"
  [ "$(wc -l < "$T/page.txt")" -gt 20 ] || fail "$(basename "$pg") renders to almost nothing"
done
opts() { grep -o -- '--[a-z][a-z0-9-]*' | sort -u; }
# options of the OPTIONS section (up to the next heading at column 0) of a rendered page
man_opts() { MANWIDTH=1000 man -l "$1" 2>/dev/null | col -b | awk '/^[A-Z]/ { on = ($0 ~ /^OPTIONS/) } on' | opts; }
bad=0
for p in $progs; do
  # a help text naming another program's option ("mural-render --list-scenes") refers to it
  others=$(echo murald mural-render mural-imgdiff mural-mpi | tr ' ' '\n' | grep -vx -- "$p" | paste -sd'|')
  "$P/bin/$p" --help | sed -E "s/(^|[^a-z-])($others) --[a-z-]+/\1/g" | opts > "$T/help.opts"
  [ -s "$T/help.opts" ] || fail "$p --help printed no option"
  man_opts "$P/share/man/man1/$p.1" > "$T/man.opts"
  [ -s "$T/man.opts" ] || fail "$p.1 has no OPTIONS section with options"
  for o in $(comm -23 "$T/help.opts" "$T/man.opts"); do
    echo "$p: $o is printed by $p --help but not documented in OPTIONS of $p.1" >&2; bad=1
  done
  # --help and --version are every program's; the page may document them when --help is quiet
  for o in $(comm -13 "$T/help.opts" "$T/man.opts" | grep -vx -e --help -e --version); do
    echo "$p: $o is documented in $p.1 but not printed by $p --help" >&2; bad=1
  done
  echo "$p: $(wc -l < "$T/help.opts") long options, --help and $p.1 agree"
done
[ "$bad" = 0 ] || fail "--help and the man pages disagree (above)"

# --- the installed mural-render, on a built-in scene and an installed example scene
cd "$T"   # nothing from the source tree's working directory
"$P/bin/mural-render" mesh --size 160x120 -o "$T/inst.png" > /dev/null || fail "installed mural-render failed"
"$BBIN/mural-render" mesh --size 160x120 -o "$T/ref.png" > /dev/null || fail "mural-render failed"
"$P/bin/mural-imgdiff" "$T/inst.png" "$T/ref.png" > /dev/null || fail "installed mural-render's frame differs"
"$P/bin/mural-render" "$P/share/mural/scenes/bunny.scene" --size 160x120 -o "$T/bunny.png" \
  > /dev/null || fail "installed mural-render cannot render the installed bunny scene"
"$BBIN/mural-render" "$SRC/scenes/bunny.scene" --size 160x120 -o "$T/bunny-ref.png" > /dev/null ||
  fail "mural-render scenes/bunny.scene failed"
"$P/bin/mural-imgdiff" "$T/bunny.png" "$T/bunny-ref.png" > /dev/null || fail "installed bunny scene renders differently"

# --- the installed script starts the installed murald; the installed mural renders a frame
mkdir -m 700 "$T/run"
export MURAL_RUN=$T/run
base=$((21000 + ($$ * 13) % 28000)) up=""
for try in 1 2 3; do
  if "$P/share/mural/scripts/local-cluster.sh" up 1 --base-port $((base + 7 * try)) > "$T/up.log" 2>&1; then
    up=1; break
  fi
done
[ -n "$up" ] || { cat "$T/up.log"; fail "installed local-cluster.sh up failed"; }
pid=$(cat "$T/run/murald-0.pid")
exe=$(readlink "/proc/$pid/exe")
[ "$exe" = "$P/bin/murald" ] || fail "local-cluster.sh started $exe, not the installed murald"
for _ in $(seq 50); do grep -q "programs in" "$T/run/murald-0.log" && break; sleep 0.1; done
grep -q "programs in $P/libexec/mural\$" "$T/run/murald-0.log" ||
  fail "the installed murald does not serve $P/libexec/mural: $(cat "$T/run/murald-0.log")"
timeout 60 "$P/bin/mural" render mesh --frames 0:1 --quiet -o "$T/vm/%04d.png" > "$T/render.log" 2>&1 ||
  { cat "$T/render.log"; fail "installed mural render failed"; }
"$BBIN/mural-render" mesh -o "$T/vm-ref.png" > /dev/null || fail "mural-render failed"
"$P/bin/mural-imgdiff" "$T/vm/0000.png" "$T/vm-ref.png" > /dev/null || fail "the cluster frame differs"
FRAMES=2 "$P/share/mural/scripts/render-orbit.sh" mesh "$T/run/hosts" "$T/orbit" 2 > "$T/orbit.log" 2>&1 ||
  { cat "$T/orbit.log"; fail "installed render-orbit.sh failed"; }
[ -s "$T/orbit/0001.png" ] || fail "render-orbit.sh wrote no frame 1"
"$P/share/mural/scripts/local-cluster.sh" down > /dev/null || fail "installed local-cluster.sh down failed"
for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
kill -0 "$pid" 2>/dev/null && fail "murald $pid still runs after local-cluster.sh down"
echo "install: ok"
