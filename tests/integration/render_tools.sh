#!/usr/bin/env bash
# mural-render and mural-imgdiff end to end: every built-in mesh scene renders, a tile equals
# the same rectangle of the full frame, and the tools' exit codes follow their --help.
set -u
BUILD=${BUILD:-build}
bin=$BUILD/bin
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
expect() { # expected-status, command...
  local want=$1; shift
  "$@" >"$tmp/out" 2>"$tmp/err"; local got=$?
  [ "$got" -eq "$want" ] || { cat "$tmp/out" "$tmp/err"; fail "'$*' exited $got, expected $want"; }
}
ext=png
# drawn PGM: pixels of a 160x120 depth image (header "P5\n160 120\n255\n", 15 bytes) nearer
# than the far plane (255)
drawn() { tail -c +16 "$1" | od -An -v -tu1 | tr -s ' ' '\n' | grep -c '^\([0-9]\|[0-9][0-9]\|1[0-9][0-9]\|2[0-4][0-9]\|25[0-4]\)$'; }

expect 0 "$bin/mural-render" --help
expect 0 "$bin/mural-imgdiff" --help
expect 0 "$bin/mural-render" --list-scenes
for s in mesh skewed volume; do grep -qx "$s" "$tmp/out" || fail "--list-scenes lacks $s"; done
scenes=$(cat "$tmp/out")

# every built-in mesh scene, small, with stats: the PNG decodes at the asked size, the depth
# image shows geometry over 1-99% of the frame, and 1 and 2 threads give the same frame
for s in $scenes; do
  case $s in volume|mixed) continue ;; esac      # no depth plane (premultiplied float)
  expect 0 "$bin/mural-render" "$s" --size 160x120 -o "$tmp/$s.$ext" --stats "$tmp/$s.json" \
    --depth "$tmp/$s.pgm" --threads 2
  grep -q '"render_s"' "$tmp/$s.json" || fail "$s: no stats"
  [ "$(head -c 15 "$tmp/$s.pgm" | tr '\n' ' ')" = "P5 160 120 255 " ] || fail "$s: depth header"
  n=$(drawn "$tmp/$s.pgm")
  [ "$n" -gt 192 ] && [ "$n" -lt 19008 ] || fail "$s: $n of 19200 pixels drawn"
  expect 0 "$bin/mural-render" "$s" --size 160x120 -o "$tmp/$s-1.$ext" --threads 1
  expect 0 "$bin/mural-imgdiff" "$tmp/$s.$ext" "$tmp/$s-1.$ext"
  grep -q "differing_pixels 0 of 19200" "$tmp/out" || fail "$s: $(cat "$tmp/out")"
done

# a tile against the full-frame crop: identical, for 1 and 2 threads
expect 0 "$bin/mural-render" mesh --size 256x192 -o "$tmp/full.$ext" --depth "$tmp/full.pgm"
[ "$(head -c 15 "$tmp/full.pgm" | tr '\n' ' ')" = "P5 256 192 255 " ] || fail "depth image header"
expect 0 "$bin/mural-render" mesh --size 256x192 --tile 37,21,101,77 --threads 1 -o "$tmp/tile.$ext"
expect 0 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/tile.$ext" --offset 37,21
grep -q "differing_pixels 0 of 7777" "$tmp/out" || fail "tile differs: $(cat "$tmp/out")"
expect 0 "$bin/mural-render" mesh --size 256x192 --threads 2 -o "$tmp/full2.$ext"
expect 0 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/full2.$ext"

# imgdiff exit codes: different frames differ (1) unless the threshold allows it (0)
expect 0 "$bin/mural-render" mesh --size 256x192 --frame 5 -o "$tmp/f5.$ext"
expect 1 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/f5.$ext"
grep -q "psnr" "$tmp/out" || fail "imgdiff printed no psnr"
expect 0 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/f5.$ext" --max-diff 255 --heatmap "$tmp/heat.$ext"
expect 0 "$bin/mural-imgdiff" "$tmp/heat.$ext" "$tmp/heat.$ext"        # decodes, 256x192
grep -q "differing_pixels 0 of 49152" "$tmp/out" || fail "heat map: $(cat "$tmp/out")"
expect 1 "$bin/mural-imgdiff" "$tmp/heat.$ext" "$tmp/full.$ext"        # and shows something
expect 2 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/missing.$ext"
expect 2 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/tile.$ext"            # sizes differ
expect 2 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/tile.$ext" --offset 200,0
expect 2 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/f5.$ext" --max-diff x
expect 2 "$bin/mural-imgdiff" "$tmp/full.$ext"
printf 'P6\n4 4\n255\nxx' > "$tmp/trunc.ppm"
expect 2 "$bin/mural-imgdiff" "$tmp/full.$ext" "$tmp/trunc.ppm"
grep -q "trunc.ppm" "$tmp/err" || fail "error message does not name the file"

# the built-in volume scene with the default renderer (the ray caster), tile = crop
expect 0 "$bin/mural-render" volume --size 96x80 -o "$tmp/vol.$ext"
expect 0 "$bin/mural-render" volume --size 96x80 --tile 13,9,50,41 -o "$tmp/volt.$ext"
expect 0 "$bin/mural-imgdiff" "$tmp/vol.$ext" "$tmp/volt.$ext" --offset 13,9
expect 1 "$bin/mural-render" volume --size 96x80 --renderer raster -o "$tmp/x.$ext"
grep -q "has none" "$tmp/err" || fail "no reason given for a mesh renderer on a volume scene"

# a scene file naming a built-in mesh and a PLY file relative to the scene's folder
mkdir -p "$tmp/sc"
cp tests/data/bunny.ply "$tmp/sc/"
cat > "$tmp/sc/two.scene" <<'SCENE'
image 96 80
eye 0 0.1 0.4
center 0 0.1 0
mesh bunny.ply
  color 0.9 0.8 0.6
  cull back
mesh builtin:cube
  scale 0.05
  translate 0.08 0.1 0
  shading flat
SCENE
expect 0 "$bin/mural-render" "$tmp/sc/two.scene" -o "$tmp/two.$ext"
expect 0 "$bin/mural-render" "$tmp/sc/two.scene" --tile 10,20,50,40 -o "$tmp/two_t.$ext"
expect 0 "$bin/mural-imgdiff" "$tmp/two.$ext" "$tmp/two_t.$ext" --offset 10,20
printf 'image 10 10\nfov 190\n' > "$tmp/sc/bad.scene"
expect 2 "$bin/mural-render" "$tmp/sc/bad.scene" -o "$tmp/x.$ext"   # bad input (doc/exit-codes.md)
grep -q "bad.scene:2" "$tmp/err" || fail "scene error does not name file and line: $(cat "$tmp/err")"

# mural-render usage errors
expect 2 "$bin/mural-render" no-such-scene -o "$tmp/x.$ext"
expect 2 "$bin/mural-render" mesh
expect 2 "$bin/mural-render" mesh -o "$tmp/x.$ext" --renderer nope
expect 2 "$bin/mural-render" mesh -o "$tmp/x.$ext" --frame 99
expect 2 "$bin/mural-render" mesh -o "$tmp/x.$ext" --tile 1,2,3
expect 1 "$bin/mural-render" mesh --size 64x64 -o "$tmp/x.$ext" --tile 60,0,10,10
expect 2 "$bin/mural-render" mesh --size 64x64 -o "$tmp/x.tif"   # refused before rendering

# OSMesa, when built: same tile property, close to the rasterizer
if "$bin/mural-render" sphere --size 128x128 --renderer osmesa -o "$tmp/o.$ext" 2>/dev/null; then
  expect 0 "$bin/mural-render" mesh --size 256x192 --renderer osmesa -o "$tmp/ofull.$ext"
  expect 0 "$bin/mural-render" mesh --size 256x192 --renderer osmesa --tile 37,21,101,77 -o "$tmp/otile.$ext"
  expect 0 "$bin/mural-imgdiff" "$tmp/ofull.$ext" "$tmp/otile.$ext" --offset 37,21
  expect 0 "$bin/mural-imgdiff" "$tmp/ofull.$ext" "$tmp/full.$ext" --max-diff 2   # measured 1
else
  echo "SKIP: render_tools: the OSMesa checks (mural-render --renderer osmesa is not built)"
fi
echo "render_tools: ok"
