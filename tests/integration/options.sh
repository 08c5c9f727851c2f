#!/usr/bin/env bash
# The front door (issue 15, items 3-8 and 10): scene options equal scene lines bit for bit in
# mural-render and mural render; bad values are refused with exit 2 and what was expected;
# -o is checked before any work and leaves nothing behind; every program has --version and
# says "unknown option"; one table of exit codes; the stats lines' fields; mural-render's
# progress on a terminal only; the default run directory when $USER is unset.
. "$(dirname "$0")/vm_common.inc"
R=$BIN/mural-render
NODE=$NODEDIR/mural-node
T=$WORK/t
mkdir -p "$T"
expect() { # expected-status, command...
  local want=$1; shift
  "$@" > "$T/out" 2> "$T/err"; local got=$?
  [ "$got" -eq "$want" ] || { cat "$T/out" "$T/err" >&2; fail "'$*' exited $got, expected $want"; }
}
has() { grep -q -- "$1" "$T/err" || { cat "$T/err" >&2; fail "stderr of the last command lacks '$1'"; }; }

# ---- item 3: the scene options are scene lines after the scene's last line ------------------
cat > "$T/base.scene" <<'SCENE'
image 96 80
eye 0 0 3
mesh builtin:sphere
  color 0.9 0.7 0.4
SCENE
{ cat "$T/base.scene"; printf 'image 72 56\neye 0.6 0.5 2.4\ncenter 0 0.1 0\nup 0 1 0.2\nfov 33\n'
  printf 'background 0.2 0.3 0.4\ncolor 0.3 0.6 0.9\n'; } > "$T/lines.scene"
opts=(--size 72x56 --eye 0.6,0.5,2.4 --center 0,0.1,0 --up 0,1,0.2 --fov 33
      --set 'background 0.2 0.3 0.4' --set color=0.3,0.6,0.9)
expect 0 "$R" "$T/lines.scene" -o "$T/lines.png"
expect 0 "$R" "$T/base.scene" "${opts[@]}" -o "$T/opts.png"
cmp -s "$T/lines.png" "$T/opts.png" || fail "mural-render: the options differ from the same scene lines"
expect 0 "$R" "$T/base.scene" -o "$T/base.png" --size 72x56
cmp -s "$T/base.png" "$T/opts.png" && fail "mural-render: the options changed nothing"
# a transfer function of several points on one line replaces the scene's
cat > "$T/vol.scene" <<'SCENE'
image 64 48
volume builtin:blobs
  tf 0 0 0 0 0
  tf 0.5 1 0.5 0 0.3
  tf 1 1 1 1 0.9
SCENE
sed '/tf /d' "$T/vol.scene" > "$T/vol2.scene"
echo "  tf 0.2 0 0 0 0 0.6 0.2 0.4 1 0.6 1 1 1 1 1" >> "$T/vol2.scene"
expect 0 "$R" "$T/vol2.scene" -o "$T/vol2.png"
expect 0 "$R" "$T/vol.scene" --set 'tf 0.2 0 0 0 0 0.6 0.2 0.4 1 0.6 1 1 1 1 1' -o "$T/volset.png"
cmp -s "$T/vol2.png" "$T/volset.png" || fail "mural-render: --set 'tf ...' differs from the scene's tf"
# a built-in scene takes them too, and the volume knobs after them
expect 0 "$R" volume --size 64x48 -o "$T/bv.png"
expect 0 "$R" volume --size 64x48 --set 'tf 0 0 0 0 0 1 0.2 0.9 0.3 1' --eye 0.4,0.3,2.8 -o "$T/bvset.png"
cmp -s "$T/bv.png" "$T/bvset.png" && fail "mural-render: --set on the built-in volume changed nothing"
echo "scene options: mural-render frames equal the scene lines"

# bad values: exit 2, naming the option and what was expected, in both programs (mural render
# checks them before it reaches for the cluster: its hostfile here names nothing that answers)
printf '127.0.0.1:1 slots=1\n' > "$T/nohosts"
bad=("--size 0x5|expected WxH" "--size 64|expected WxH" "--eye 1,2|expected X,Y,Z"
     "--eye a,b,c|expected X,Y,Z" "--center 1,2,3,4|expected X,Y,Z" "--up 1,,2|expected X,Y,Z"
     "--fov 0|0 < DEG < 180" "--fov 180|0 < DEG < 180" "--fov x|0 < DEG < 180"
     "--set |expected a scene line" "--set =3|expected a scene line"
     "--set bogus=1|expected a scene keyword" "--set fov=999|expected a field of view"
     "--set tf=0,0,0,0,0,1,1,1|expected a 'volume PATH' line before")
for b in "${bad[@]}"; do
  o=${b%%|*} msg=${b#*|} opt=${o%% *} val=${o#* }
  expect 2 "$R" "$T/base.scene" -o "$T/x.png" "$opt" "$val"; has "$msg"
  expect 2 "$BIN/mural" render "$T/base.scene" --discard --hostfile "$T/nohosts" --secret "$WORK/secret" "$opt" "$val"
  has "$msg"
done
expect 2 "$R" "$T/base.scene" -o "$T/x.png" --fov; has "--fov needs a value"
echo "scene options: ${#bad[@]} bad values refused by both programs with exit 2"

# ---- item 5: --version and unknown options, every program -----------------------------------
progs=("$BIN/murald" "$BIN/mural" "$R" "$BIN/mural-imgdiff" "$NODE")
[ -x "$BIN/mural-mpi" ] && command -v mpirun > /dev/null && progs+=("$BIN/mural-mpi")
version=$(sed -n 's/^#define MURAL_VERSION *"\(.*\)"/\1/p' core/version.h)
[ -n "$version" ] || fail "no MURAL_VERSION in core/version.h"
for p in "${progs[@]}"; do
  n=$(basename "$p")
  run=("$p")
  if [ "$n" = mural-mpi ]; then       # as tests/integration/mpi.sh: loopback only
    run=(env OMPI_MCA_btl_vader_single_copy_mechanism=none TMPDIR="$WORK" timeout 60 mpirun
         --oversubscribe --mca btl self,vader,tcp --mca btl_tcp_if_include lo
         --mca oob_tcp_if_include lo)
    [ "$(id -u)" = 0 ] && run+=(--allow-run-as-root)
    run+=(-n 1 "$p")
  fi
  expect 0 "${run[@]}" --version
  grep -qx "$n $version (stats format [0-9]*)" "$T/out" || fail "$n --version: '$(cat "$T/out")'"
  expect 2 "${run[@]}" --no-such-option
  has "unknown option --no-such-option"
  expect 0 "${run[@]}" --help
  grep -q "3 cannot reach the cluster" "$T/out" || fail "$n --help has no exit-code table"
done
expect 2 "$R" mesh -o "$T/x.png" --foo; has "unknown option --foo"
expect 2 "$BIN/mural" render mesh --discard --foo; has "unknown option --foo"
expect 2 "$BIN/mural" hosts --foo; has "unknown option --foo"
echo "--version, unknown options and the exit-code table: ${#progs[@]} programs"

# ---- item 4: -o checked before any work, nothing left behind --------------------------------
for o in "$T/new/%04d.jpg" "$T/new/%04d" "$T/new/%d%d.png" "$T/base.scene/%04d.png"; do
  expect 2 "$R" mesh --frames 0:2 -o "$o"
  expect 2 "$BIN/mural" render mesh --frames 0:2 -o "$o" --hostfile "$T/nohosts" --secret "$WORK/secret"
  has "output\|unknown image type"
done
[ ! -e "$T/new" ] || fail "a refused -o left $T/new behind"
chmod 500 "$T" 2>/dev/null
if [ "$(id -u)" != 0 ]; then
  expect 2 "$R" mesh -o "$T/ro/x.png"; has "cannot write in folder"
fi
chmod 700 "$T"
expect 0 "$R" mesh --size 32x24 -o "$T/made/a/b/x.png"        # missing folders are made
[ -f "$T/made/a/b/x.png" ] || fail "mural-render did not make the missing folders"
echo "-o: bad names, types and folders refused before rendering, missing folders made"

# ---- item 6: exit codes -----------------------------------------------------------------------
printf 'localhost:x slots=2\n' > "$T/badhosts"
expect 2 "$BIN/mural" hosts --hostfile "$T/badhosts" --secret "$WORK/secret"; has "badhosts:1"
expect 2 "$BIN/mural" render mesh --discard --hostfile "$T/badhosts" --secret "$WORK/secret"
expect 2 "$BIN/mural" hosts --hostfile "$T/missing-hosts" --secret "$WORK/secret"
expect 2 "$BIN/mural" hosts --hostfile "$T/nohosts" --secret "$T/missing-secret"
expect 3 "$BIN/mural" hosts --hostfile "$T/nohosts" --secret "$WORK/secret"
has "cannot reach the cluster"
expect 2 "$R" "$T/no-such.scene" -o "$T/x.png"; has "no built-in scene or scene file"
expect 2 "$BIN/mural" render "$T/no-such.scene" --discard --hostfile "$T/nohosts" --secret "$WORK/secret"
has "no built-in scene or scene file"
expect 2 "$R" no-such-scene -o "$T/x.png"
printf 'image 8 8\nfov 190\n' > "$T/bad.scene"
expect 2 "$R" "$T/bad.scene" -o "$T/x.png"; has "bad.scene:2"
expect 2 "$BIN/mural" render "$T/bad.scene" --discard --hostfile "$T/nohosts" --secret "$WORK/secret"
has "bad.scene:2"
for v in "--mode|sort-first or sort-last" "--precision|float, half or u8"
do
  expect 2 "$BIN/mural" render mesh --discard "${v%%|*}" bogus; has "${v#*|}"
done
expect 2 "$BIN/mural" render mesh --discard --zlib 12; has "expected 0..9"
expect 2 "$BIN/mural" render mesh --discard --orbit q:0:1:2; has "AXIS x, y or z"
expect 2 "$BIN/mural" render mesh --discard --balance bogus; has "static, dynamic, adaptive, reactive"
expect 2 "$BIN/mural" render mesh --discard --mode sort-last --compose bogus; has "direct, bswap, tree"
expect 2 "$BIN/mural" render mesh --discard --renderer bogus; has "raster, osmesa, volume, mixed"
expect 2 "$R" mesh -o "$T/x.png" --renderer bogus; has "raster, osmesa, volume or mixed"
expect 2 "$BIN/murald" --foreground --log-level loud; has "debug, info, warn, error or off"
expect 2 "$R" "$T/vol.scene" -o "$T/x.png" --skip maybe; has "'on' or 'off'"
expect 2 "$R" "$T/vol.scene" -o "$T/x.png" --brick 12; has "4, 8, 16 or 32"
echo "exit codes: hostfile and secret errors 2, unreachable 3, missing and bad scenes 2 in both"

# ---- one daemon: plurals, scene options across the cluster, stats -------------------------------
start_daemon 127.0.0.1
H=(--hostfile "$WORK/hosts" --secret "$WORK/secret")
expect 0 "$BIN/mural" hosts "${H[@]}"
grep -q "^1 of 1 host up, 3 slots$" "$T/out" || fail "mural hosts: '$(tail -1 "$T/out")'"
expect 0 timeout 120 "$BIN/mural" render "$T/base.scene" "${opts[@]}" --nodes 1 --frames 0:1 \
  -o "$T/c/%04d.png" --stats "$T/sf.jsonl" "${H[@]}"
has "mural: 1 frame in .* on 1 node;"
"$BIN/mural-imgdiff" "$T/c/0000.png" "$T/lines.png" > "$T/out" ||
  fail "mural render: the options differ from the scene lines: $(cat "$T/out")"
# a built-in with options goes to the nodes as the built-in's name and the lines
vo=(--size 64x48 --eye 0.4,0.3,2.8 --set 'tf 0 0 0 0 0 1 0.2 0.9 0.3 1' --step 0.02)
expect 0 "$R" volume "${vo[@]}" -o "$T/bvref.png"
expect 0 timeout 120 "$BIN/mural" render volume "${vo[@]}" --nodes 2 --frames 0:1 -o "$T/w/%04d.png" \
  "${H[@]}" --quiet
"$BIN/mural-imgdiff" "$T/w/0000.png" "$T/bvref.png" > "$T/out" ||
  fail "sort-first of the built-in with options differs from mural-render: $(cat "$T/out")"
expect 0 timeout 120 "$BIN/mural" render volume "${vo[@]}" --mode sort-last --nodes 2 --orbit y:0:10:2 \
  --precision half -o "$T/v/%04d.png" --stats "$T/sl.jsonl" "${H[@]}" --quiet
"$BIN/mural-imgdiff" "$T/v/0000.png" "$T/bvref.png" --max-diff 6 > "$T/out" ||
  fail "sort-last of the built-in with options differs from mural-render: $(cat "$T/out")"
echo "scene options: mural render frames equal mural-render's, file and built-in"

# ---- item 7: the stats lines' fields (doc/stats.md) ---------------------------------------------
expect 0 "$R" mesh --size 48x32 --frames 0:3 --discard --stats "$T/mr.json"
python3 - "$T/sf.jsonl" "$T/sl.jsonl" "$T/mr.json" "$version" <<'PY' || fail "stats fields"
import json, sys, datetime
def ts(s):
    assert s.endswith("Z"), s
    return datetime.datetime.strptime(s, "%Y-%m-%dT%H:%M:%S.%fZ")
sf = [json.loads(l) for l in open(sys.argv[1])]
sl = [json.loads(l) for l in open(sys.argv[2])]
assert len(sf) == 1 and len(sl) == 2, (len(sf), len(sl))
for mode, lines in (("sort-first", sf), ("sort-last", sl)):
    for d in lines:
        assert d["mode"] == mode, d["mode"]
        assert d["stats_format"] == 2 and d["version"] == sys.argv[4], d
        assert d["wall_s"] > 0 and d["latency_s"] > 0 and d["write_s"] >= 0, d
        r = d["run"]
        assert r["program"] == "mural", r
        assert r["setup_s"] > 0 and r["load_s"] > 0 and r["partition_s"] >= 0, r
        assert ts(r["started"]) <= ts(d["time"]), (r["started"], d["time"])
        assert r["hosts"] and r["hosts"][0]["host"] == "127.0.0.1" and r["hosts"][0]["up"] is True, r
        assert r["hosts"][0]["slots"] == 3 and r["launcher_host"], r
        assert all(n["stages"]["render"] >= 0 for n in d["nodes"])
assert sf[0]["balance"] == "dynamic"
assert all(d["precision"] == "half" and d["compose"] == "bswap" for d in sl), sl
assert sl[0]["run"]["partition_s"] > 0
m = json.load(open(sys.argv[3]))
assert m["stats_format"] == 2 and m["version"] == sys.argv[4] and m["program"] == "mural-render"
assert m["host"] and ts(m["started"]) <= ts(m["ended"])
assert m["setup_s"] >= 0 and m["load_s"] > 0 and m["load_s"] == m["open_s"]
assert len(m["frame_wall_s"]) == 3 and all(t > 0 for t in m["frame_wall_s"]), m["frame_wall_s"]
assert m["frames"] == 3 and m["width"] == 48 and m["renderer"] == "raster"
PY
if [ -x "$BIN/mural-mpi" ] && command -v mpirun > /dev/null; then
  (cd "$T" && env OMPI_MCA_btl_vader_single_copy_mechanism=none TMPDIR="$WORK" timeout 120 mpirun \
     --oversubscribe --mca btl self,vader,tcp --mca btl_tcp_if_include lo --mca oob_tcp_if_include lo \
     $([ "$(id -u)" = 0 ] && echo --allow-run-as-root) -n 3 "$BIN/mural-mpi" mesh --size 48x32 \
     --frames 0:1 --discard --stats "$T/mpi.jsonl" --quiet) > "$T/out" 2>&1 || fail "mural-mpi: $(cat "$T/out")"
  python3 - "$T/mpi.jsonl" "$version" <<'PY' || fail "mural-mpi stats fields"
import json, sys
d = json.loads(open(sys.argv[1]).readline())
assert d["stats_format"] == 2 and d["version"] == sys.argv[2] and d["wall_s"] > 0, d
r = d["run"]
assert r["program"] == "mural-mpi" and sum(h["ranks"] for h in r["hosts"]) == 3, r
assert r["load_s"] > 0, r
PY
fi
echo "stats: format, version, times, hosts and names in both modes and in mural-render"

# ---- item 8: mural-render's progress, on a terminal only ---------------------------------------
expect 0 "$R" mesh --size 32x24 --frames 0:3 --discard
grep -q "frame 3/3" "$T/err" && fail "progress printed although stderr is not a terminal"
if command -v script > /dev/null && script -qec true /dev/null > /dev/null 2>&1; then
  script -qec "$R mesh --size 32x24 --frames 0:3 --discard" /dev/null > "$T/tty" 2>&1 < /dev/null ||
    fail "mural-render on a terminal failed: $(cat "$T/tty")"
  grep -q "frame 3/3 .* fps" "$T/tty" || fail "no progress on a terminal: $(cat -v "$T/tty")"
  script -qec "$R mesh --size 32x24 --frames 0:3 --discard --quiet" /dev/null > "$T/tty" 2>&1 < /dev/null
  grep -q "frame" "$T/tty" && fail "--quiet did not silence the progress: $(cat -v "$T/tty")"
  echo "progress: on a terminal, not elsewhere, not with --quiet"
else
  echo "SKIP: options: the terminal progress check (no working script(1) for a pseudo-terminal)"
fi

# ---- item 10: the run directory when $USER (and XDG_RUNTIME_DIR) is unset -----------------------
mkdir -m 700 "$T/home"
rd=$(env -u USER -u LOGNAME -u XDG_RUNTIME_DIR -u MURAL_RUN HOME="$T/home" TMPDIR="$T" \
     bash -c '. scripts/rundir.sh && mural_rundir create') || fail "scripts/rundir.sh made no run directory"
[ -d "$rd" ] && [ "$(stat -c %a "$rd")" = 700 ] || fail "run directory $rd not private"
env -u USER -u LOGNAME -u XDG_RUNTIME_DIR -u MURAL_RUN -u MURAL_HOSTS -u MURAL_SECRET \
  HOME="$T/home" "$BIN/mural" hosts > "$T/out" 2> "$T/err"
has "hostfile $rd/hosts:"
cp "$WORK/hosts" "$rd/hosts"; cp "$WORK/secret" "$rd/secret"
env -u USER -u LOGNAME -u XDG_RUNTIME_DIR -u MURAL_RUN -u MURAL_HOSTS -u MURAL_SECRET \
  HOME="$T/home" "$BIN/mural" hosts > "$T/out" 2> "$T/err" || fail "mural hosts with the scripts' run directory: $(cat "$T/err")"
grep -q "1 of 1 host up" "$T/out" || fail "mural hosts: $(cat "$T/out")"
# with HOME empty both take the password database's home (bash's ~ would be the current
# directory): the record file they read is the same
h=$(getent passwd "$(id -u)" | cut -d: -f6)
top=$PWD
got=$(cd "$T" && env -u USER -u XDG_RUNTIME_DIR -u MURAL_RUN HOME= bash -c \
      '. "$1"/scripts/rundir.sh || exit 9; mural_rundir 2>&1 >/dev/null' sh "$top"; echo "rc=$?")
case $got in *"rc=9"*) fail "rundir.sh: cannot source it";; esac
case $got in *"$T/.mural"*) fail "rundir.sh with HOME='' looked in the current directory: '$got' (expected $h)";; esac
echo "run directory: the scripts and mural agree without \$USER ($rd)"
echo "options: ok"
