#!/usr/bin/env bash
# The launcher's output side (issue 13) across real daemons: --discard writes nothing, --stats
# lines carry the frame interval, latency and per-task stages in both modes, --trace is valid
# trace-event JSON with a track per task, frames written by the writer threads (PNG at
# --png-level) are bit-identical to mural-render's, and the summary says which load-balance
# figure it prints when the nodes outnumber the cores.
. "$(dirname "$0")/vm_common.inc"
for a in 127.0.0.1 127.0.0.2; do start_daemon "$a"; done
M() { timeout 120 "$BIN/mural" render "$@" --hostfile "$WORK/hosts" --secret "$WORK/secret" --quiet; }
for f in 0 1; do
  "$BIN/mural-render" mesh --frame $f -o "$WORK/ref$f.png" > /dev/null || fail "mural-render frame $f"
done

# usage: exactly one of -o and --discard
M mesh --frames 0:1 2> /dev/null; [ $? = 2 ] || fail "no -o and no --discard must be a usage error"
M mesh --frames 0:1 --discard -o "$WORK/x/%d.png" 2> /dev/null
[ $? = 2 ] || fail "-o with --discard must be a usage error"
M mesh --frames 0:1 --discard --png-level 12 2> /dev/null; [ $? = 2 ] || fail "--png-level 12 accepted"

# sort-first, --discard, stats and trace
M mesh --mode sort-first --nodes 3 --frames 0:2 --discard --stats "$WORK/sf.jsonl" \
  --trace "$WORK/sf.json" 2> "$WORK/log" || { cat "$WORK/log" >&2; fail "sort-first --discard failed"; }
grep -q "first frame done" "$WORK/log" || fail "no start-up time in the summary"
[ ! -e "$WORK/x" ] || fail "--discard wrote something"
python3 - "$WORK/sf.jsonl" "$WORK/sf.json" 3 <<'PY' || fail "sort-first stats or trace"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
assert len(lines) == 2, lines
for d in lines:
    for k in ("wall_s", "latency_s", "written_latency_s", "write_s", "collector", "master"):
        assert k in d, k
    assert d["latency_s"] > 0 and d["wall_s"] > 0
    for n in d["nodes"]:
        st = n["stages"]
        for k in ("wait", "render", "encode", "send", "collect"):
            assert st[k] >= 0, k
    assert sum(n["stages"]["render"] for n in d["nodes"]) > 0
ev = json.load(open(sys.argv[2]))["traceEvents"]
names = {e["tid"]: e["args"]["name"] for e in ev if e.get("name") == "thread_name"}
for r in range(2, 2 + int(sys.argv[3])):
    assert names.get(r) == "node %d" % r, names
assert names.get(1) == "collector" and names.get(0) == "master (launcher)", names
boxes = [e for e in ev if e.get("ph") == "X"]
assert all(e["dur"] >= 0 and e["ts"] >= 0 for e in boxes)
for r in range(2, 2 + int(sys.argv[3])):
    assert any(e["tid"] == r and e["name"] == "render" for e in boxes), r
assert any(e["tid"] == 1 and e["name"] == "finish" for e in boxes)
PY

# sort-last to PNG through the writer threads: bit-identical, write stage measured
M mesh --mode sort-last --nodes 2 --frames 0:2 -o "$WORK/sl/%04d.png" --png-level 9 \
  --stats "$WORK/sl.jsonl" --trace "$WORK/sl.json" 2> "$WORK/log" ||
  { cat "$WORK/log" >&2; fail "sort-last to png failed"; }
for f in 0 1; do
  "$BIN/mural-imgdiff" "$WORK/sl/000$f.png" "$WORK/ref$f.png" > /dev/null || fail "sort-last frame $f differs"
done
python3 - "$WORK/sl.jsonl" "$WORK/sl.json" <<'PY' || fail "sort-last stats or trace"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
assert len(lines) == 2
for d in lines:
    assert d["mode"] == "sort-last" and d["write_s"] > 0 and d["written_latency_s"] >= d["latency_s"] > 0
    for n in d["nodes"]:
        for k in ("wait", "render", "composite", "encode", "send"):
            assert n["stages"][k] >= 0, k
ev = json.load(open(sys.argv[2]))["traceEvents"]
assert any(e.get("name") == "write" and e["tid"] >= 1000 for e in ev)
PY

# the summary's load-balance figure: dedicated replay when on-demand nodes outnumber cores
n=$(( $(getconf _NPROCESSORS_ONLN) + 1 ))
[ "$n" -le 6 ] || exit 0                                  # a big machine: nothing to show
M mesh --mode sort-first --balance dynamic --nodes "$n" --frames 0:1 --discard 2> "$WORK/log" ||
  { cat "$WORK/log" >&2; fail "sort-first on $n nodes failed"; }
grep -q "lb_dedicated" "$WORK/log" || { cat "$WORK/log" >&2; fail "no dedicated-node LB with $n nodes"; }
M mesh --mode sort-first --balance static --nodes 2 --frames 0:1 --discard 2> "$WORK/log" || fail "static run"
grep -q "in-run" "$WORK/log" || { cat "$WORK/log" >&2; fail "static run: no in-run LB"; }
echo "pipeline_out: ok"
