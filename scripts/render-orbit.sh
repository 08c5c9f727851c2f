#!/usr/bin/env bash
# Example: render a full orbit of a scene sort-first across the hosts of a hostfile.
#
#   scripts/render-orbit.sh SCENE [HOSTFILE] [OUTDIR] [FRAMES]
#
# SCENE is a scene file (doc/scene-format.md) or a built-in scene (mural-render --list-scenes).
# HOSTFILE defaults to $MURAL_RUN/hosts (what scripts/local-cluster.sh up writes), OUTDIR to
# ./orbit-out, FRAMES to 36 (one every 10 degrees about the y axis).  Environment: BALANCE
# [dynamic], NODES [the hostfile's slots], ZLIB [off], SECRET [$MURAL_RUN/secret], MURAL_BIN
# [build/bin, or PREFIX/bin when installed].  The frames go to OUTDIR/NNNN.png, per-frame statistics to OUTDIR/stats.jsonl.
# Exit status: mural's (0 all frames written, 1 the run failed, 2 bad usage, 3 no cluster).
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
. "$here/scripts/rundir.sh"
bin=$(mural_bindir "$here")   # build/bin in the source tree, PREFIX/bin installed
run=$(mural_rundir 2>/dev/null) || run=/nonexistent   # HOSTFILE and SECRET given, then
scene=${1:?usage: render-orbit.sh SCENE [HOSTFILE] [OUTDIR] [FRAMES]}
hosts=${2:-$run/hosts}
outdir=${3:-orbit-out}
frames=${4:-36}
secret=${SECRET:-$run/secret}
[ -f "$hosts" ] || { echo "render-orbit: no hostfile $hosts (scripts/local-cluster.sh up 3?)" >&2; exit 2; }

echo "== hosts in $hosts"
"$bin/mural" hosts --hostfile "$hosts" --secret "$secret" || exit 3

opts=(--balance "${BALANCE:-dynamic}" --orbit "y:0:360:$frames")
[ -n "${NODES:-}" ] && opts+=(--nodes "$NODES")
[ -n "${ZLIB:-}" ] && opts+=(--zlib "$ZLIB")
mkdir -p "$outdir"
echo "== rendering $scene: $frames frames, ${opts[*]}"
"$bin/mural" render "$scene" --hostfile "$hosts" --secret "$secret" "${opts[@]}" \
  -o "$outdir/%04d.png" --stats "$outdir/stats.jsonl"
rc=$?
if [ $rc = 0 ]; then
  echo "frames: $(cd "$outdir" && pwd)/0000.png .. $(printf %04d $((frames - 1))).png"
  echo "statistics: $(cd "$outdir" && pwd)/stats.jsonl (one JSON object per frame)"
fi
exit $rc
