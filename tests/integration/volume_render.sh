#!/usr/bin/env bash
# mural-render with the volume ray caster, end to end: the built-in "volume" scene renders,
# the image does not depend on the thread count, the stats name the renderer, a scene
# without a volume is refused with a message, and the volume speed knobs work.  Run by `make test` with BUILD set.
set -eu
build=${BUILD:-build}
bin="$build/bin/mural-render"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "volume_render: $*" >&2; exit 1; }

"$bin" volume --renderer volume --size 96x64 --threads 1 -o "$tmp/one.ppm" --stats "$tmp/s.json" \
  || fail "render with 1 thread failed"
"$bin" volume --renderer volume --size 96x64 --threads 2 -o "$tmp/two.ppm" || fail "render with 2 threads failed"
cmp -s "$tmp/one.ppm" "$tmp/two.ppm" || fail "1 and 2 threads differ"
head -c 2 "$tmp/one.ppm" | grep -q P6 || fail "not a PPM"
[ "$(wc -c < "$tmp/one.ppm")" -ge $((96 * 64 * 3)) ] || fail "image too small"
grep -q '"renderer": "volume"' "$tmp/s.json" || fail "stats do not name the volume renderer"
# not all background: some pixel byte differs from the first one
[ "$(tail -c $((96 * 64 * 3)) "$tmp/one.ppm" | od -An -v -tu1 | tr -s ' ' '\n' | sort -u | wc -l)" -gt 10 ] \
  || fail "image is flat"
if "$bin" sphere --renderer volume -o "$tmp/x.ppm" 2> "$tmp/err"; then fail "a mesh scene rendered as a volume"; fi
grep -Eq "no volume|has none" "$tmp/err" || fail "no message for a scene without a volume: $(cat "$tmp/err")"
# the speed knobs: skipping off gives the same image; termination off and pre-integration
# change it; step auto reports the step it chose; bad values are usage errors (exit 2)
"$bin" volume --renderer volume --size 96x64 --threads 2 --skip off -o "$tmp/noskip.ppm" || fail "--skip off failed"
cmp -s "$tmp/one.ppm" "$tmp/noskip.ppm" || fail "skipping on and off differ"
"$bin" volume --renderer volume --size 96x64 --ert 1 --brick 8 -o "$tmp/noert.ppm" || fail "--ert 1 --brick 8 failed"
"$bin" volume --renderer volume --size 96x64 --preint -o "$tmp/pi.ppm" || fail "--preint failed"
cmp -s "$tmp/one.ppm" "$tmp/pi.ppm" && fail "--preint changed nothing"
"$bin" volume --renderer volume --size 48x32 --step auto:40 -o "$tmp/auto.ppm" 2> "$tmp/auto.err" \
  || fail "--step auto:40 failed: $(cat "$tmp/auto.err")"
grep -q "step auto 40 dB: step" "$tmp/auto.err" || fail "step auto did not report its step: $(cat "$tmp/auto.err")"
for bad in "--brick 5" "--ert 0" "--ert 2" "--skip maybe" "--step auto:x"; do
  rc=0; "$bin" volume --renderer volume --size 16x16 $bad -o "$tmp/bad.ppm" 2>/dev/null || rc=$?
  [ "$rc" = 2 ] || fail "'$bad' gave exit $rc, expected 2"
done
echo "volume_render: ok"
