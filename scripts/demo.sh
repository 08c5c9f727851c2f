#!/usr/bin/env bash
# make demo: starts a local cluster of three daemons on 127.0.0.1, renders the built-in mesh
# scene sort-first, the built-in volume scene and the mixed scene (meshes inside the volume)
# sort-last across it, writes PNGs, checks the
# first frame of each against the single-node renderer, and stops the cluster (also when
# something fails).
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$(cd "$here/$build/bin" && pwd)
out=${DEMO_OUT:-$here/demo-out}
export MURAL_RUN=$(mktemp -d /tmp/mural-demo.XXXXXX)
port=$((17000 + ($$ % 2000) * 3))
cleanup() { bash "$here/scripts/local-cluster.sh" down >/dev/null 2>&1; rm -rf "$MURAL_RUN"; }
trap cleanup EXIT
bash "$here/scripts/local-cluster.sh" up 3 --base-port "$port" --bin "$bin" || exit 1
rm -rf "$out"; mkdir -p "$out"
rc=0
echo "== sort-first: built-in 'mesh' scene, 6 render nodes, dynamic balancing, 12-frame orbit"
"$bin/mural" render mesh --mode sort-first --balance dynamic --nodes 6 --orbit y:0:330:12 \
  -o "$out/sort-first/%04d.png" --stats "$out/sort-first.jsonl" || rc=1
echo "== sort-last: built-in 'volume' scene, 4 render nodes, binary swap, 8-frame orbit"
"$bin/mural" render volume --mode sort-last --compose bswap --nodes 4 --orbit y:0:315:8 \
  -o "$out/sort-last/%04d.png" --stats "$out/sort-last.jsonl" || rc=1
echo "== sort-last: built-in 'mixed' scene (meshes inside the volume), 3 render nodes, 4-frame orbit"
"$bin/mural" render mixed --mode sort-last --nodes 3 --orbit y:0:270:4 \
  -o "$out/mixed/%04d.png" --stats "$out/mixed.jsonl" || rc=1
if [ $rc = 0 ]; then
  "$bin/mural-render" mesh --frame 0 -o "$out/mesh-one-node.png" >/dev/null &&
    "$bin/mural-imgdiff" "$out/sort-first/0000.png" "$out/mesh-one-node.png" | sed 's/^/sort-first frame 0 vs one node: /'
  "$bin/mural-render" volume --frame 0 -o "$out/volume-one-node.png" >/dev/null &&
    "$bin/mural-imgdiff" "$out/sort-last/0000.png" "$out/volume-one-node.png" --max-diff 1 | sed 's/^/sort-last frame 0 vs one node: /'
  "$bin/mural-render" mixed --frame 0 -o "$out/mixed-one-node.png" >/dev/null &&
    "$bin/mural-imgdiff" "$out/mixed/0000.png" "$out/mixed-one-node.png" --max-diff 1 | sed 's/^/mixed sort-last frame 0 vs one node: /'
  echo "demo: frames in $out/sort-first/, $out/sort-last/ and $out/mixed/, statistics in $out/*.jsonl"
else
  echo "demo: a run failed (see above)" >&2
fi
exit $rc
