#!/usr/bin/env bash
# mural session --view (doc/session.md) in a real headless browser: the page is served on
# 127.0.0.1 behind its token (a wrong or missing token, a request over the size bound are
# refused; an idle connection is dropped within its time bound); Debian's chromium loads the
# page, the frame appears, a simulated drag on it becomes `camera` and `render frame`
# commands of the session and a new frame arrives (the page's #selftest writes what it saw
# into the DOM, which --dump-dom prints).  chromium is installed when missing (apt-get); the
# browser part is skipped (77) with a message when it cannot be installed or started.
. "$(dirname "$0")/vm_common.inc"
start_daemon 127.0.0.1
export MURAL_RUN=$WORK/run
mkdir -m 700 "$MURAL_RUN"
DATA=$(cd tests/data && pwd)
sed -e "s#\.\./tests/data#$DATA#" -e 's/^image .*/image 128 128/' scenes/liver.scene > "$WORK/liver.scene"
timeout 120 "$BIN/mural" session --name view --no-input --view 0 --hostfile "$WORK/hosts" \
  --secret "$WORK/secret" > "$WORK/out" 2> "$WORK/err" &
SP=$!
trap 'kill -TERM $SP 2>/dev/null; cleanup' EXIT
for _ in $(seq 100); do grep -q "view http" "$WORK/err" && break; sleep 0.1; done
url=$(grep -o 'http://127\.0\.0\.1:[0-9]*/?t=[0-9a-f]*' "$WORK/err") || fail "no view address: $(cat "$WORK/err")"
base=${url%%/?t=*}; tok=${url##*t=}
[ ${#tok} -eq 32 ] || fail "token of 32 hex digits expected: $tok"
code() { curl -s -o /dev/null -w '%{http_code}' --max-time 10 "$@"; }
[ "$(code "$base/?t=0123456789abcdef0123456789abcdef")" = 403 ] || fail "a wrong token must be refused"
[ "$(code "$base/state")" = 403 ] || fail "a missing token must be refused"
[ "$(code -X POST --data 'quit' "$base/cmd?t=x$tok")" = 403 ] || fail "a longer token must be refused"
head -c 70000 /dev/zero | tr '\0' a > "$WORK/big"
[ "$(code -H "X-Big: $(cat "$WORK/big")" "$base/state?t=$tok")" = 413 ] || fail "an over-long request must be refused"
[ "$(code "$base/?t=$tok")" = 200 ] || fail "the page"
curl -s --max-time 10 "$base/?t=$tok" | grep -q '<script>' || fail "the page has its script inline"
curl -s --max-time 10 "$base/?t=$tok" | grep -Eq '(src|href)="https?:' && fail "the page must load no external assets"
# an idle connection is dropped within the 3 s bound; a request after it is answered
exec 3<>"/dev/tcp/127.0.0.1/${base##*:}"
t0=$(date +%s)
[ "$(code "$base/state?t=$tok")" = 200 ] || fail "a request behind an idle connection"
[ $(( $(date +%s) - t0 )) -le 6 ] || fail "the idle connection held the server too long"
exec 3>&-
snd() { timeout 60 "$BIN/mural" send view "$@"; }
snd set -nodes 2 >/dev/null && snd open >/dev/null && snd load "$WORK/liver.scene" >/dev/null &&
  snd output none >/dev/null && snd render frame | grep -q '^ok render 1 frames' || fail "session commands"
[ "$(code "$base/frame?t=$tok")" = 200 ] || fail "the frame"
[ "$(curl -s --max-time 10 -X POST --data 'bogus' "$base/cmd?t=$tok" | cut -c1-7)" = "error: " ] ||
  fail "a bad command from the page answers error"

# the browser
CHROME=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$CHROME" ] && [ "$(id -u)" = 0 ]; then
  DEBIAN_FRONTEND=noninteractive timeout 600 apt-get install -y chromium > "$WORK/apt.log" 2>&1 || true
  CHROME=$(command -v chromium || true)
fi
[ -n "$CHROME" ] || { echo "SKIP: no chromium (apt-get install -y chromium failed)"; exit 77; }
tc=$(date +%s.%N)
n0=$(grep -c '^ok render' "$WORK/out")
timeout 60 "$CHROME" --headless --no-sandbox --disable-gpu --user-data-dir="$WORK/chrome" \
  --virtual-time-budget=6000 --dump-dom "$url#selftest" > "$WORK/dom" 2> "$WORK/chrome.log"
rc=$?
if ! grep -q '<html' "$WORK/dom"; then
  echo "SKIP: chromium did not start (rc $rc): $(tail -3 "$WORK/chrome.log")"; exit 77
fi
grep -o '<div id="result">selftest: [^<]*' "$WORK/dom" || fail "the page's selftest did not finish: $(grep -o '<div id="result">[^<]*' "$WORK/dom")"
grep -q 'selftest: ok frames' "$WORK/dom" || fail "no new frame after the drag"
echo "chromium part: $(echo "$(date +%s.%N) - $tc" | bc) s"
n1=$(grep -c '^ok render' "$WORK/out")
[ "$n1" -gt "$n0" ] || fail "the drag did not render through the session"
grep -q '^ok camera' "$WORK/out" || fail "the drag did not send a camera command"
snd quit >/dev/null
wait $SP
echo "session_view: ok"
