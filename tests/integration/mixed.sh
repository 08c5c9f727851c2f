#!/usr/bin/env bash
# Meshes inside a volume (the mixed renderer; doc/volume.md and doc/sort-last.md, "Mixed
# scenes") across real daemons: three murald on 127.0.0.1-3.  mural render picks the mixed
# renderer by itself; sort-first frames are bit-identical to mural-render's, sort-last
# frames (P = 2, 3, 4, every strategy) within 1/255, with the eye outside the volume over a
# 2-frame orbit and inside it.  Also: the example of doc/scene-format.md renders with the
# volume showing (it differs from the meshes alone), and the built-in scene `mixed` exists.
. "$(dirname "$0")/vm_common.inc"
for a in 127.0.0.1 127.0.0.2 127.0.0.3; do start_daemon "$a"; done
scene() {   # scene NAME EYE CENTER ORBIT
  cat > "$WORK/$1.scene" <<SCENE
image 64 48
background 0.05 0.05 0.1
eye $2
center $3
fov 50
near 0.05
far 10
orbit y $4
mesh builtin:sphere
  scale 0.35
  translate -0.05 0.05 0.1
  color 0.9 0.3 0.2
mesh builtin:torus
  scale 0.4
  translate 0.45 0.35 -0.2
  shading flat
mesh builtin:cube
  scale 3 0.05 3
  translate 0 -0.8 0
  color 0.4 0.8 0.4
volume builtin:blobs
  tf 0 0 0 0 0
  tf 0.2 0.3 0.5 1 0
  tf 0.4 0.4 0.6 1 0.05
  tf 0.7 1 0.8 0.5 0.3
  tf 1 1 1 1 0.8
  tf_unit 0.02
  shade on
SCENE
}
scene out "0.8 0.9 3.6" "0 0 0" "0 120 2"
scene in "0.15 -0.1 0.55" "0.9 0.4 -0.6" "0 0 2"
for s in out in; do
  for f in 0 1; do
    "$BIN/mural-render" "$WORK/$s.scene" --frame $f -o "$WORK/$s-ref$f.png" \
      --stats "$WORK/$s-ref.json" >/dev/null || fail "mural-render $s frame $f"
  done
  grep -q '"renderer": "mixed"' "$WORK/$s-ref.json" || fail "mural-render did not pick mixed"
  "$BIN/mural-render" "$WORK/$s.scene" --renderer raster -o "$WORK/$s-mesh.png" >/dev/null ||
    fail "mural-render $s --renderer raster"
  ! "$BIN/mural-imgdiff" "$WORK/$s-ref0.png" "$WORK/$s-mesh.png" --max-diff 8 >/dev/null ||
    fail "$s: the mixed frame looks like the meshes alone"
done
M() { timeout 120 "$BIN/mural" render "$@" --hostfile "$WORK/hosts" --secret "$WORK/secret" \
        --quiet; }
check() {   # check SCENE OUTDIR MAXDIFF WHAT
  for f in 0 1; do
    "$BIN/mural-imgdiff" "$2/000$f.png" "$WORK/$1-ref$f.png" --max-diff "$3" >/dev/null ||
      fail "$4: frame $f differs from mural-render by more than $3"
  done
}
for s in out in; do
  out="$WORK/$s-sf"
  M "$WORK/$s.scene" --mode sort-first --nodes 3 -o "$out/%04d.png" 2> "$WORK/log" ||
    { cat "$WORK/log" >&2; fail "mixed $s sort-first: mural render failed"; }
  check "$s" "$out" 0 "mixed $s sort-first"
  cases="direct:3 bswap:2 tree:4"
  [ $s = in ] && cases="bswap:4 direct:2"
  for cp in $cases; do
    out="$WORK/$s-${cp%:*}-${cp#*:}"
    M "$WORK/$s.scene" --mode sort-last --nodes "${cp#*:}" --compose "${cp%:*}" \
      -o "$out/%04d.png" 2> "$WORK/log" ||
      { cat "$WORK/log" >&2; fail "mixed $s sort-last $cp: mural render failed"; }
    check "$s" "$out" 1 "mixed $s sort-last $cp"
  done
done
echo "mixed: sort-first bit-identical, sort-last within 1/255 (eye outside: direct 3, bswap 2, tree 4; inside: bswap 4, direct 2)"
# The example of doc/scene-format.md, as written there, in a scenes/ folder next to a link
# to tests/ (its mesh path is relative to the scene's folder), at a small size
doc=doc/scene-format.md
mkdir -p "$WORK/d/scenes"
ln -s "$(pwd)/tests" "$WORK/d/tests"
ex=$WORK/d/scenes/example.scene
sed -n '/^    # A bunny inside a volume/,/^      shade on/p' "$doc" | sed 's/^    //' > "$ex"
grep -q '^volume builtin:' "$ex" || fail "$doc: example not found"
"$BIN/mural-render" "$ex" --size 160x120 -o "$WORK/doc.png" >/dev/null ||
  fail "the example of $doc does not render"
"$BIN/mural-render" "$ex" --size 160x120 --renderer raster -o "$WORK/doc-mesh.png" >/dev/null ||
  fail "the example of $doc: meshes alone"
! "$BIN/mural-imgdiff" "$WORK/doc.png" "$WORK/doc-mesh.png" --max-diff 8 >/dev/null ||
  fail "the example of $doc shows no volume"
cmp -s "$ex" scenes/bunny-volume.scene || fail "scenes/bunny-volume.scene is not the example of $doc"
"$BIN/mural-render" --list-scenes | grep -qx mixed || fail "no built-in scene 'mixed'"
echo "mixed: the example of $doc renders with its volume; scenes/bunny-volume.scene is it"
