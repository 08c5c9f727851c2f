#!/usr/bin/env bash
# A new user's first contact (issue 15 items 2 and 15) end to end: `mural info` on a volume,
# a mesh, a built-in and a scene prints the numbers the data defines; the liver with no eye
# renders a non-empty frame in mural-render and both parallel modes; an empty frame is
# warned about once per run with its frame numbers, in mural-render and mural; --aa 1 is
# byte-identical to no --aa, --aa 2 of mural render matches mural-render --aa 2, and bad
# --aa values are refused with exit 2.
. "$(dirname "$0")/vm_common.inc"
D=$(cd "$(dirname "$0")/../data" && pwd)
expect() { # status, command...
  local want=$1; shift
  "$@" > "$WORK/out" 2> "$WORK/err"; local got=$?
  [ "$got" -eq "$want" ] || { cat "$WORK/out" "$WORK/err" >&2; fail "'$*' exited $got, expected $want"; }
}
has() { grep -qF -- "$1" "$WORK/out" || { cat "$WORK/out" >&2; fail "mural info $2: no '$1'"; }; }

# mural info: numbers from the files' definitions (tests/data/README.md, the fixture README)
expect 0 "$BIN/mural" info "$D/liver.nhdr"
has "438 x 353 x 165 samples of uint8" liver
has "spacing     0.617188 0.617188 1.33333" liver
has "world box   (0, 0, 0) .. (269.711, 217.25, 218.666)" liver   # (dim - 1) * spacing
has "min 0, max 255" liver
has "25511310 bytes" liver                                         # 438 * 353 * 165
has "what a scene naming this file with no eye line gets" liver
has "distinct    5: 0 (86.31%) 84 (" liver             # the labels of tests/data/README.md
has "8 of 8 corners of the world box in view" liver
expect 0 "$BIN/mural" info "$D/fixtures/nrrd/ramp.nrrd"
has "min 0, max 23, mean 11.5" ramp
has "distinct    24 values" ramp
grep -qE '^ +\[ +0, +16\) +16 ' "$WORK/out" || { cat "$WORK/out" >&2; fail "ramp: histogram bin 0"; }
grep -qE '^ +\[ +16, +32\) +8 ' "$WORK/out" || { cat "$WORK/out" >&2; fail "ramp: histogram bin 1"; }
expect 0 "$BIN/mural" info "$D/bunny.ply"
has "75408 triangles" bunny
printf 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 0 0\nvertex 0 3 0\nendloop\nendfacet\nendsolid t\n' > "$WORK/t.stl"
expect 0 "$BIN/mural" info "$WORK/t.stl"
has "3 vertices, 1 triangles" stl
has "world box   (0, 0, 0) .. (2, 3, 0)" stl
printf '# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nSPACING 1 2 3\nORIGIN 5 0 0\nPOINT_DATA 8\nSCALARS s unsigned_char 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7\n' > "$WORK/t.vtk"
expect 0 "$BIN/mural" info "$WORK/t.vtk"
has "world box   (5, 0, 0) .. (6, 2, 3)" vtk                        # origin + (dim - 1) * spacing
has "min 0, max 7, mean 3.5" vtk
expect 0 "$BIN/mural" info builtin:cube
has "24 vertices, 12 triangles" cube   # 4 corners a face: flat normals
expect 0 "$BIN/mural" info volume
has "built-in scene volume" volume
has "as the scene gives it" volume
expect 1 "$BIN/mural" info "$WORK/none.nrrd"
grep -q "none.nrrd" "$WORK/err" || fail "mural info: a missing file is not named"
expect 2 "$BIN/mural" info
cat > "$WORK/liver.scene" <<SCENE
image 64 48
volume $D/liver.nhdr
  tf 0    0   0   0   0
  tf 70   0   0   0   0
  tf 84   0.7 0.25 0.2 0.03
  tf 85   0.9 0.55 0.35 0.05
  tf 100  0   0   0   0
  tf 127  0.3 0.45 0.95 0.5
  tf 140  0   0   0   0
  tf 255  1   1   0.9 0.9
SCENE
expect 0 "$BIN/mural" info "$WORK/liver.scene"
has "fitted to the data: the scene has no eye line" scene
grep -qE "opacity > 0 on 13\.[0-9]+% of the samples" "$WORK/out" || { cat "$WORK/out" >&2; fail "liver: visible share"; }

# the liver with no eye renders something, without a warning
expect 0 "$BIN/mural-render" "$WORK/liver.scene" -o "$WORK/liver.png"
grep -q warning "$WORK/err" && fail "mural-render warned on the fitted liver: $(cat "$WORK/err")"
expect 0 "$BIN/mural-imgdiff" "$WORK/liver.png" "$WORK/liver.png"
# an image of background only would equal a render of nothing: compare with the eye-at-default one
sed 's/^image 64 48$/image 64 48\neye 0 0 3\norbit y 0 20 3/' "$WORK/liver.scene" > "$WORK/black.scene"
mkdir -p "$WORK/black"
expect 0 "$BIN/mural-render" "$WORK/black.scene" -o "$WORK/black/%04d.png" --frames 0:3
[ "$(grep -c warning "$WORK/err")" = 1 ] || fail "mural-render: expected one warning: $(cat "$WORK/err")"
grep -q "3 of 3 frames came out empty (every pixel the background): frames 0, 1, 2; \`mural info" "$WORK/err" ||
  fail "mural-render: warning text: $(cat "$WORK/err")"
rc=0; "$BIN/mural-imgdiff" "$WORK/liver.png" "$WORK/black/0000.png" > "$WORK/out" || rc=$?
[ $rc = 1 ] || fail "the fitted liver frame equals the empty one"

# --aa: 1 is byte-identical to none; bad values refused
expect 0 "$BIN/mural-render" sphere --size 64x48 -o "$WORK/a0.png"
expect 0 "$BIN/mural-render" sphere --size 64x48 -o "$WORK/a1.png" --aa 1
cmp -s "$WORK/a0.png" "$WORK/a1.png" || fail "--aa 1 differs from no --aa"
expect 0 "$BIN/mural-render" sphere --size 64x48 -o "$WORK/a3.png" --aa 3
rc=0; "$BIN/mural-imgdiff" "$WORK/a0.png" "$WORK/a3.png" > "$WORK/out" || rc=$?
[ $rc = 1 ] || fail "--aa 3 changed nothing"
for bad in 0 17 -1 x 2.5; do
  expect 2 "$BIN/mural-render" sphere -o "$WORK/bad.png" --aa "$bad"
  grep -q "bad value for --aa .* (expected 1..16" "$WORK/err" || fail "mural-render --aa $bad: $(cat "$WORK/err")"
  expect 2 "$BIN/mural" render sphere --discard --aa "$bad"
  grep -q "bad value for --aa" "$WORK/err" || fail "mural --aa $bad: $(cat "$WORK/err")"
done

# the parallel modes over real daemons
start_daemon 127.0.0.1
start_daemon 127.0.0.2
M() { timeout 120 "$BIN/mural" render "$@" --hostfile "$WORK/hosts" --secret "$WORK/secret" --quiet; }
for mode in sort-first sort-last; do
  expect 0 M "$WORK/liver.scene" --mode $mode --nodes 2 -o "$WORK/$mode-liver/%04d.png"
  grep -q warning "$WORK/err" && fail "$mode: warned on the fitted liver"
  expect 0 "$BIN/mural-imgdiff" "$WORK/$mode-liver/0000.png" "$WORK/liver.png" --max-diff 1
  expect 0 M "$WORK/black.scene" --mode $mode --nodes 2 -o "$WORK/$mode-black/%04d.png"
  [ "$(grep -c warning "$WORK/err")" = 1 ] || fail "$mode: expected one warning: $(cat "$WORK/err")"
  grep -q "3 of 3 frames came out empty (every pixel the background): frames 0, 1, 2; \`mural info" "$WORK/err" ||
    fail "$mode: warning text: $(cat "$WORK/err")"
  expect 0 M mesh --mode $mode --nodes 3 --frames 0:1 --aa 2 -o "$WORK/$mode-aa/%04d.png"
done
expect 0 "$BIN/mural-render" mesh -o "$WORK/mesh-aa.png" --aa 2
expect 0 "$BIN/mural-imgdiff" "$WORK/sort-first-aa/0000.png" "$WORK/mesh-aa.png"
expect 0 "$BIN/mural-imgdiff" "$WORK/sort-last-aa/0000.png" "$WORK/mesh-aa.png"
echo "frontdoor: info numbers, fitted liver in 3 programs, empty-frame warnings, --aa checks pass"
