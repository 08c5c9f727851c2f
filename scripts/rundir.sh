# The private run directory of the development scripts (sourced by local-cluster.sh,
# netns-cluster.sh, render-orbit.sh; tools/mural.c looks in the same places):
#   1. $MURAL_RUN if set,
#   2. else $XDG_RUNTIME_DIR/mural if XDG_RUNTIME_DIR is set,
#   3. else the directory named in ~/.mural/rundir, made by `mktemp -d` when first needed.
# Whatever it is, it must be a directory (not a symlink) owned by us with no group or other
# permission bits; anything else is refused, never repaired, since someone else may have
# planted files in it.  Never /tmp/mural-$USER: a predictable name another user can create.

# mural_rundir_ok DIR: 0 if DIR is private to us, else prints why on stderr.
mural_rundir_ok() {
  local d=$1 owner mode
  if [ -L "$d" ] || [ ! -d "$d" ]; then
    echo "run directory $d: not a directory (or a symbolic link): refused" >&2; return 1
  fi
  owner=$(stat -c %u "$d") mode=$(stat -c %a "$d")
  if [ "$owner" != "$(id -u)" ]; then
    echo "run directory $d: owned by uid $owner, not by us (uid $(id -u)): refused" >&2; return 1
  fi
  if [ $((8#$mode & 8#077)) != 0 ]; then
    echo "run directory $d: mode $mode gives group or others access: refused (chmod 700 it" \
         "if you trust what is in it)" >&2; return 1
  fi
}

# mural_rundir [create]: prints the run directory; with "create" makes it if missing.
mural_rundir() {
  local create=${1:-} d="" rec home
  # the home directory as mural finds it (tools/lib/cluster.c): $HOME unless empty, else the
  # password database's, else "."; never `~`, which is the current directory when HOME=""
  home=${HOME:-}
  [ -n "$home" ] || home=$(getent passwd "$(id -u)" 2> /dev/null | cut -d: -f6)
  [ -n "$home" ] || home=.
  rec=$home/.mural/rundir
  if [ -n "${MURAL_RUN:-}" ]; then d=$MURAL_RUN
  elif [ -n "${XDG_RUNTIME_DIR:-}" ]; then d=$XDG_RUNTIME_DIR/mural
  else
    if [ -f "$rec" ] && [ ! -L "$rec" ]; then d=$(head -n1 "$rec"); fi
    if [ -z "$d" ] || [ ! -d "$d" ]; then
      [ "$create" = create ] || { echo "no run directory (see $rec); start a cluster first" >&2; return 1; }
      mkdir -p -m 700 "$home/.mural" && mural_rundir_ok "$home/.mural" || return 1
      d=$(mktemp -d "${TMPDIR:-/tmp}/mural.XXXXXXXX") || return 1
      [ -L "$rec" ] && { echo "$rec is a symbolic link: refused" >&2; return 1; }
      (umask 077; echo "$d" > "$rec.$$" && mv -f "$rec.$$" "$rec") || return 1
    fi
  fi
  if [ "$create" = create ] && [ ! -e "$d" ] && [ ! -L "$d" ]; then
    (umask 077; mkdir -p "$(dirname "$d")" && mkdir -m 700 "$d") || return 1
  fi
  mural_rundir_ok "$d" || return 1
  printf '%s\n' "$d"
}

# mural_bindir TREE: where the programs are for a script of TREE (the parent of its scripts/
# folder): $MURAL_BIN if set; TREE/build/bin in a source tree; PREFIX/bin when the script is
# installed as PREFIX/share/mural/scripts/ (make install).
mural_bindir() {
  if [ -n "${MURAL_BIN:-}" ]; then printf '%s\n' "$MURAL_BIN"
  elif [ -f "$1/Makefile" ] && [ -d "$1/core" ]; then printf '%s\n' "$1/build/bin"
  elif [ -x "$1/../../bin/murald" ]; then (cd "$1/../../bin" && pwd)
  else printf '%s\n' "$1/build/bin"
  fi
}
