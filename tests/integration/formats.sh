#!/usr/bin/env bash
# Formats a user brings (issue 15, items 13 and 14), rendered end to end:
#  - one volume stored as NRRD uint16 (the reference), int16 (both byte orders), float and
#    double, legacy .vtk (BINARY and ASCII, int16), .vti (appended raw and zlib, int16):
#    every mural-render frame within 1/255 of the uint16 one; a .vti (zlib blocks) and a
#    BINARY .vtk in sort-last (box loads) within 1/255 of mural-render;
#  - the liver as a label volume (`sample nearest`, `label` lines): sort-last and
#    sort-first within 1/255 of mural-render, and nearest differs from trilinear;
#  - the bunny as binary and ASCII STL: bit-identical to the PLY in mural-render and in
#    sort-last.
. "$(dirname "$0")/vm_common.inc"
CONV="$TBIN/mural-fmtconv"
DATA=$(cd tests/data && pwd)
R() { "$BIN/mural-render" "$@" >/dev/null 2> "$WORK/rlog" || { cat "$WORK/rlog" >&2; fail "mural-render $*"; }; }
D() {   # D A B MAX WHAT
  "$BIN/mural-imgdiff" "$1" "$2" --max-diff "$3" > "$WORK/dlog" ||
    { cat "$WORK/dlog" >&2; fail "$4: differs by more than $3/255"; }
}

# ---- volumes ----
"$CONV" gen "$WORK/u16.nrrd" 48 || fail "gen"
"$CONV" volume "$WORK/u16.nrrd" "$WORK/i16.nrrd" int16 || fail "int16 nrrd"
"$CONV" volume "$WORK/u16.nrrd" "$WORK/i16be.nrrd" int16 big || fail "int16 big nrrd"
"$CONV" volume "$WORK/u16.nrrd" "$WORK/f.nrrd" float || fail "float nrrd"
"$CONV" volume "$WORK/u16.nrrd" "$WORK/d.nrrd" double big || fail "double nrrd"
"$CONV" volume "$WORK/i16.nrrd" "$WORK/b.vtk" int16 binary || fail "vtk binary"
"$CONV" volume "$WORK/i16.nrrd" "$WORK/a.vtk" int16 ascii || fail "vtk ascii"
"$CONV" volume "$WORK/b.vtk" "$WORK/r.vti" int16 raw || fail "vti raw"
"$CONV" volume "$WORK/a.vtk" "$WORK/z.vti" int16 zlib || fail "vti zlib"
[ "$("$CONV" info "$WORK/z.vti")" = "$("$CONV" info "$WORK/u16.nrrd" | sed 's/ 2 / 3 /')" ] ||
  fail "z.vti does not hold the uint16 values: $("$CONV" info "$WORK/z.vti")"
vscene() {   # vscene FILE > scene
  cat <<SCENE
image 96 80
eye 2.4 1.7 3.9
center 0 0 0.5
near 0.1
far 20
orbit y 0 50 2
volume $1
  tf 0 0 0 0 0
  tf 150 0.2 0.3 0.9 0
  tf 500 0.9 0.5 0.2 0.2
  tf 1000 1 1 0.9 0.9
  tf_unit 0.05
  shade on
SCENE
}
for f in u16.nrrd i16.nrrd i16be.nrrd f.nrrd d.nrrd b.vtk a.vtk r.vti z.vti; do
  vscene "$WORK/$f" > "$WORK/$f.scene"
  for fr in 0 1; do R "$WORK/$f.scene" --frame $fr -o "$WORK/$f-$fr.png"; done
done
for f in i16.nrrd i16be.nrrd f.nrrd d.nrrd b.vtk a.vtk r.vti z.vti; do
  for fr in 0 1; do D "$WORK/$f-$fr.png" "$WORK/u16.nrrd-$fr.png" 1 "$f frame $fr"; done
done
# the frames show the volume: not flat, and the two orbit frames differ
if "$BIN/mural-imgdiff" "$WORK/u16.nrrd-0.png" "$WORK/u16.nrrd-1.png" --max-diff 8 >/dev/null; then
  fail "the two volume frames are (nearly) the same: nothing rendered?"
fi
echo "volumes: int16/float/double NRRD, .vtk (binary, ascii), .vti (raw, zlib) within 1/255 of uint16"

for a in 127.0.0.1 127.0.0.2 127.0.0.3; do start_daemon "$a"; done
M() { timeout 120 "$BIN/mural" render "$@" --hostfile "$WORK/hosts" --secret "$WORK/secret" --quiet; }
for f in z.vti b.vtk; do
  M "$WORK/$f.scene" --mode sort-last --nodes 3 -o "$WORK/sl-$f/%04d.png" 2> "$WORK/log" ||
    { cat "$WORK/log" >&2; fail "sort-last $f"; }
  for fr in 0 1; do D "$WORK/sl-$f/000$fr.png" "$WORK/$f-$fr.png" 1 "sort-last $f frame $fr"; done
done
echo "volumes: sort-last (P = 3) of .vti zlib and .vtk binary within 1/255 of mural-render"

# ---- label volume ----
lscene() {   # lscene nearest|linear
  cat <<SCENE
image 96 72
eye 135 -420 160
center 135 109 110
up 0 0 1
fov 40
near 100
far 1200
orbit z 0 90 2
ambient 0.3
volume $DATA/liver.nhdr
  sample $1
  label 0 0 0 0 0
  label 84 0.7 0.25 0.2 0.03
  label 85 0.9 0.55 0.35 0.05
  label 127 0.3 0.45 0.95 0.5
  label 255 1 1 0.9 0.08
  tf_unit 1
  step 0.6
SCENE
}
lscene nearest > "$WORK/ln.scene"
lscene linear > "$WORK/ll.scene"
for fr in 0 1; do
  R "$WORK/ln.scene" --frame $fr -o "$WORK/ln-$fr.png"
  R "$WORK/ll.scene" --frame $fr -o "$WORK/ll-$fr.png"
done
if "$BIN/mural-imgdiff" "$WORK/ln-0.png" "$WORK/ll-0.png" --max-diff 2 >/dev/null; then
  fail "sample nearest and linear give (nearly) the same liver image"
fi
for mode in sort-last sort-first; do
  M "$WORK/ln.scene" --mode $mode --nodes 3 -o "$WORK/ln-$mode/%04d.png" 2> "$WORK/log" ||
    { cat "$WORK/log" >&2; fail "$mode label volume"; }
  for fr in 0 1; do D "$WORK/ln-$mode/000$fr.png" "$WORK/ln-$fr.png" 1 "$mode labels frame $fr"; done
done
echo "labels: sample nearest + label table in sort-last and sort-first within 1/255 of mural-render"

# ---- STL ----
"$CONV" mesh "$DATA/bunny.ply" "$WORK/bb.stl" binary || fail "stl binary"
"$CONV" mesh "$DATA/bunny.ply" "$WORK/ba.stl" ascii || fail "stl ascii"
mscene() {
  cat <<SCENE
image 120 100
eye 0.3 0.5 2.2
center 0 0.1 0
orbit y 0 60 2
mesh $1
  scale 8
  translate 0.1 -0.8 0
  color 0.8 0.6 0.4
SCENE
}
for f in "$DATA/bunny.ply" "$WORK/bb.stl" "$WORK/ba.stl"; do
  mscene "$f" > "$WORK/$(basename "$f").scene"
  for fr in 0 1; do R "$WORK/$(basename "$f").scene" --frame $fr -o "$WORK/$(basename "$f")-$fr.png"; done
done
for fr in 0 1; do
  for f in bb.stl ba.stl; do
    cmp -s "$WORK/$f-$fr.png" "$WORK/bunny.ply-$fr.png" || fail "$f frame $fr differs from the PLY"
  done
done
M "$WORK/bb.stl.scene" --mode sort-last --nodes 3 -o "$WORK/sl-stl/%04d.png" 2> "$WORK/log" ||
  { cat "$WORK/log" >&2; fail "sort-last stl"; }
for fr in 0 1; do D "$WORK/sl-stl/000$fr.png" "$WORK/bunny.ply-$fr.png" 0 "sort-last stl frame $fr"; done
echo "stl: binary and ascii bit-identical to the PLY in mural-render and sort-last (P = 3)"
echo "formats: ok"
