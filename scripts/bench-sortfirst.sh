#!/usr/bin/env bash
# The sort-first benchmark (not a test): frames per second, load balance per strategy, bytes
# per frame (raw, RLE, RLE+zlib) and parallel overhead for P = 1, 2, 4, 8 render nodes, on
# loopback and on a network-namespace testbed shaped to 1 Gbit/s, with the baselines measured
# in the same run (raw TCP throughput on each path, the P = 1 run).  Writes
# $OUT/sortfirst.csv (one row per configuration), $OUT/tcp.csv, $OUT/sortfirst-tables.md
# (the tables of doc/sort-first.md) and, with gnuplot, the charts
# (scripts/plot-sortfirst.gp).  See doc/sort-first.md, "Benchmark".
#
#   scripts/bench-sortfirst.sh [BUILD]        (BUILD defaults to build)
#
# Environment (defaults in brackets): OUT [doc/bench], FRAMES [12] (orbit y:0:360:FRAMES),
# PS ["1 2 4 8"], SCENES ["mesh skewed"], STRATS ["static dynamic adaptive reactive"],
# NETS ["loopback netns"] (netns needs root and iproute2; skipped otherwise), ZLIB [6] (level
# of the RLE+zlib runs, made with dynamic balancing), GRAN [16] (an extra dynamic series with
# GRAN tiles per node instead of the default 4, labelled dynamic-gGRAN; 0 = none), RATE [1gbit],
# BUDGET [540] seconds for all runs (the rest are skipped and the CSV says so).
#
# Layout: one murald per "host" with slots=1; for P nodes the hostfile lists hosts 1..P+1, so
# the collector lands on host 1 (with the launcher) and render node k on host k+1.  Loopback:
# the hosts are daemons on 127.0.0.1 at different ports.  netns: host I is the namespace
# muraltb-hI of scripts/netns-testbed.sh, its daemon bound to 10.250.0.I:7421; the launcher runs
# in muraltb-h1, so every piece crosses two shaped links (node -> hub -> host 1).
#
# Cleanup: the EXIT trap stops exactly the daemons and listeners this script started (by pid,
# then SIGKILL to their process groups) and deletes the namespaces it created, also when a
# run fails or the script is interrupted.  It refuses to start the netns part if muraltb-*
# namespaces already exist (someone else's testbed).
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
bin=$(cd "$here/$build/bin" 2>/dev/null && pwd) || { echo "bench-sortfirst: no $build/bin (make first)" >&2; exit 2; }
bench=$(cd "$here/$build/bench" 2>/dev/null && pwd) || { echo "bench-sortfirst: no $build/bench (make benches first)" >&2; exit 2; }
out=${OUT:-$here/doc/bench}
frames=${FRAMES:-12}
ps=${PS:-"1 2 4 8"}
scenes=${SCENES:-"mesh skewed"}
strats=${STRATS:-"static dynamic adaptive reactive"}
nets=${NETS:-"loopback netns"}
zlevel=${ZLIB:-6}
rate=${RATE:-1gbit}
budget=${BUDGET:-540}
gran=${GRAN:-16}
for t in python3 "$bin/mural" "$bin/murald" "$bin/../libexec/mural/mural-node" "$bench/mural-bench-tcp"; do
  command -v "$t" >/dev/null || { echo "bench-sortfirst: needs $t" >&2; exit 2; }
done
maxp=1; for p in $ps; do [ "$p" -gt "$maxp" ] && maxp=$p; done
nhosts=$((maxp + 1))

WORK=$(mktemp -d /tmp/mural-bench.XXXXXX)
chmod 700 "$WORK"
PIDS=()          # daemons and listeners started here, each the leader of its process group
NETNS_UP=0
forget() {       # a reaped pid leaves PIDS, so the trap never signals a reused pid
  local keep=() q
  for q in "${PIDS[@]}"; do [ "$q" = "$1" ] || keep+=("$q"); done
  PIDS=("${keep[@]}")
}
cleanup() {
  local p
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${PIDS[@]}"; do
    for _ in $(seq 60); do kill -0 "$p" 2>/dev/null || break; sleep 0.05; done
    kill -KILL -- "-$p" 2>/dev/null || kill -KILL "$p" 2>/dev/null || true
  done
  [ "$NETNS_UP" = 1 ] && bash "$here/scripts/netns-testbed.sh" down
  rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
(umask 077; od -An -tx1 -N32 /dev/urandom | tr -d ' \n' > "$WORK/secret")
t_start=$SECONDS
mkdir -p "$out"
runs=$WORK/runs.tsv      # one line per run, summarised into the CSV at the end
: > "$runs"
failed=0

# CPU seconds (user + system, ticks) of the finished children of every daemon in DPIDS.
tck=$(getconf CLK_TCK)
child_ticks() {
  local s=0 p f
  for p in "${DPIDS[@]}"; do
    f=$(sed 's/.*) //' "/proc/$p/stat" 2>/dev/null) || continue
    set -- $f
    s=$((s + ${14} + ${15}))
  done
  echo "$s"
}
# Waits (up to 3 s) until no daemon has a child left: the run's session has been reaped.
settle() {
  local p busy
  for _ in $(seq 60); do
    busy=0
    for p in "${DPIDS[@]}"; do [ -n "$(ps -o pid= --ppid "$p")" ] && busy=1; done
    [ $busy = 0 ] && return 0
    sleep 0.05
  done
}

# start_daemons NET: one murald per host; fills DPIDS, ADDRS (host I's addr:port, I from 1).
start_daemons() {
  DPIDS=(); ADDRS=("")
  local i pid port
  for i in $(seq 1 "$nhosts"); do
    if [ "$1" = loopback ]; then
      for _ in 1 2 3 4 5; do
        port=$PORT_NEXT; PORT_NEXT=$((PORT_NEXT + 1))
        setsid "$bin/murald" --foreground --bind 127.0.0.1 --port "$port" --secret "$WORK/secret" \
          --log "$WORK/$1-murald-$i.log" &
        pid=$!; sleep 0.15
        kill -0 "$pid" 2>/dev/null && break
      done
      ADDRS+=("127.0.0.1:$port")
    else
      port=7421
      ip netns exec "muraltb-h$i" setsid "$bin/murald" --foreground --bind "10.250.0.$i" --port $port \
        --secret "$WORK/secret" --log "$WORK/$1-murald-$i.log" &
      pid=$!; sleep 0.15
      ADDRS+=("10.250.0.$i:$port")
    fi
    kill -0 "$pid" 2>/dev/null || { echo "bench-sortfirst: murald for host $i ($1) did not start" >&2; return 1; }
    PIDS+=("$pid"); DPIDS+=("$pid")
  done
  sleep 0.3      # let the last ones bind
}
stop_daemons() {
  local p
  for p in "${DPIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${DPIDS[@]}"; do
    for _ in $(seq 60); do kill -0 "$p" 2>/dev/null || break; sleep 0.05; done
    kill -KILL -- "-$p" 2>/dev/null || true
    wait "$p" 2>/dev/null
    forget "$p"
  done
  DPIDS=()
}

# link_bytes NET: bytes the hub has sent host 1 over its shaped link so far (0 on loopback):
# with the pieces' byte count this shows the tiles really crossed the 1 Gbit/s links.
link_bytes() {
  if [ "$1" = netns ]; then ip netns exec muraltb-hub cat /sys/class/net/mvh1/statistics/tx_bytes
  else echo 0; fi
}

# in_net NET CMD...: runs CMD where the launcher lives (host 1 for netns).
in_net() {
  local net=$1; shift
  if [ "$net" = netns ]; then ip netns exec muraltb-h1 "$@"; else "$@"; fi
}

# tcp_baseline NET: raw TCP MB/s from host 2 to host 1 (the path a piece takes).
tcp_baseline() {
  local net=$1 mbs
  if [ "$net" = loopback ]; then
    mbs=$("$bench/mural-bench-tcp" --mib 256 | sed -n 's/^tcp: .*: \([0-9.]*\) MB\/s$/\1/p')
  else
    ip netns exec muraltb-h1 setsid timeout 30 "$bench/mural-bench-tcp" --listen 10.250.0.1:7499 \
      > "$WORK/tcp-listen.out" &
    local lp=$!
    PIDS+=("$lp")
    mbs=$(ip netns exec muraltb-h2 timeout 30 "$bench/mural-bench-tcp" --send 10.250.0.1:7499 --mib 64 |
          sed -n 's/^tcp: .*: \([0-9.]*\) MB\/s$/\1/p')
    [ -n "$mbs" ] || kill -TERM -- "-$lp" 2>/dev/null
    wait "$lp" 2>/dev/null
    forget "$lp"
  fi
  echo "${mbs:-0}"
}

# one_run NET SCENE P BALANCE ZLIB: one `mural render`; appends a line to $runs.
one_run() {
  local net=$1 scene=$2 p=$3 bal=$4 z=$5
  local tag="$net-$scene-p$p-$bal-z$z" hf="$WORK/hosts-$1-$3"
  if [ $((SECONDS - t_start)) -ge "$budget" ]; then
    echo "  $tag: skipped (budget of $budget s used up)"
    printf '%s\t%s\t%s\t%s\t%s\tskipped\n' "$net" "$scene" "$p" "$bal" "$z" >> "$runs"
    return 0
  fi
  : > "$hf"
  for i in $(seq 1 $((p + 1))); do echo "${ADDRS[$i]} slots=1" >> "$hf"; done
  local zopt=(); [ "$z" -gt 0 ] && zopt=(--zlib "$z")
  local mbal=$bal
  case $bal in     # NAME-gR: strategy NAME with R tiles per node
    *-g*) zopt+=(--granularity "${bal##*-g}"); mbal=${bal%-g*} ;;
  esac
  local c0 c1 rc l0 l1
  settle
  c0=$(child_ticks)
  l0=$(link_bytes "$net")
  in_net "$net" /usr/bin/time -f "launcher_cpu %U %S" -o "$WORK/$tag.time" \
    timeout 90 "$bin/mural" render "$scene" --hostfile "$hf" --secret "$WORK/secret" --nodes "$p" \
    --balance "$mbal" "${zopt[@]}" --orbit "y:0:360:$frames" --timeout 30 --quiet \
    -o "$WORK/$tag/%04d.png" --stats "$WORK/$tag.jsonl" 2> "$WORK/$tag.log"
  rc=$?
  settle
  c1=$(child_ticks)
  l1=$(link_bytes "$net")
  local res; res=$(grep '^mural: .* frames in' "$WORK/$tag.log" | tail -1)
  if [ $rc != 0 ] || [ -z "$res" ]; then
    echo "  $tag: FAILED (exit $rc):" >&2; tail -5 "$WORK/$tag.log" >&2
    printf '%s\t%s\t%s\t%s\t%s\tfailed\n' "$net" "$scene" "$p" "$bal" "$z" >> "$runs"
    failed=1
    return 0
  fi
  local lcpu; lcpu=$(awk '/^launcher_cpu/ {print $2 + $3}' "$WORK/$tag.time")
  local size; size=$(python3 -c 'import struct,sys; d=open(sys.argv[1],"rb").read(24); print("%dx%d" % struct.unpack(">II", d[16:24]))' "$WORK/$tag/0000.png")
  printf '%s\t%s\t%s\t%s\t%s\tok\t%s\t%s\t%s\t%s\t%s\t%s\n' "$net" "$scene" "$p" "$bal" "$z" \
    "$res" "$WORK/$tag.jsonl" "$(echo "($c1 - $c0) / $tck" | bc -l)" "$lcpu" "$size" \
    "$((l1 - l0))" >> "$runs"
  echo "  $tag: ${res#mural: }"
  rm -rf "${WORK:?}/$tag"
}

PORT_NEXT=$((24000 + ($$ * 11) % 20000))
: > "$WORK/tcp.tsv"
for net in $nets; do
  if [ "$net" = netns ]; then
    if [ "$(id -u)" != 0 ] || ! command -v ip >/dev/null; then
      echo "== netns: skipped (needs root and iproute2)"; continue
    fi
    if ip netns list | grep -qE '^muraltb-(hub|h[0-9]+)( |$)'; then
      echo "== netns: skipped (muraltb-* namespaces already exist: someone else's testbed)"; continue
    fi
    NETNS_UP=1
    bash "$here/scripts/netns-testbed.sh" up "$nhosts" "$rate" || { failed=1; continue; }
  fi
  echo "== $net: $nhosts daemons"
  start_daemons "$net" || { failed=1; stop_daemons; continue; }
  mbs=$(tcp_baseline "$net")
  echo "  raw TCP host 2 -> host 1: $mbs MB/s"
  printf '%s\t%s\n' "$net" "$mbs" >> "$WORK/tcp.tsv"
  for scene in $scenes; do
    for p in $ps; do
      for bal in $strats; do one_run "$net" "$scene" "$p" "$bal" 0; done
      one_run "$net" "$scene" "$p" dynamic "$zlevel"
      [ "$gran" -gt 0 ] && one_run "$net" "$scene" "$p" "dynamic-g$gran" 0
    done
  done
  stop_daemons
  if [ "$net" = netns ]; then bash "$here/scripts/netns-testbed.sh" down; NETNS_UP=0; fi
done

# Summary: one CSV row per configuration; overheads against the P = 1 run of the same net,
# scene, strategy and codec.
python3 - "$runs" "$WORK/tcp.tsv" "$out/sortfirst.csv" "$out/tcp.csv" "$frames" <<'PY'
import csv, json, re, sys
runs, tcpf, outf, tcpout, frames = sys.argv[1:6]
tcp = dict(l.rstrip("\n").split("\t") for l in open(tcpf) if l.strip())
with open(tcpout, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["net", "tcp_MBps"])
    for k, v in tcp.items(): w.writerow([k, v])
rows = []
for line in open(runs):
    a = line.rstrip("\n").split("\t")
    net, scene, p, bal, z, status = a[:6]
    r = dict(net=net, scene=scene, P=int(p), balance=bal, zlib=int(z), status=status, frames=frames)
    if status == "ok":
        res, stats, proc, lcpu, size, link = a[6:12]
        m = re.search(r"(\d+) frames in ([\d.]+) s \(([\d.]+) fps\).*mean ([\d.]+) min ([\d.]+)", res)
        L = [json.loads(s) for s in open(stats) if s.strip()]
        w_, h_ = (int(v) for v in size.split("x"))
        task = sum(n["cpu_s"] for l in L for n in l["nodes"])
        nf = int(m.group(1))
        loop = float(m.group(2))
        r.update(fps=nf / loop if loop > 0 else 0.0, loop_s=loop,
                 lb=float(m.group(4)), lb_min=float(m.group(5)),
                 lb_dedicated=sum(l["lb_dedicated"] for l in L) / len(L),
                 bytes_per_frame=sum(l["bytes"] for l in L) / len(L),
                 raw_bytes_per_frame=w_ * h_ * 4, tiles_per_frame=sum(l["tasks"] for l in L) / len(L),
                 task_cpu_s=task, proc_cpu_s=float(proc) + float(lcpu),
                 tcp_MBps=float(tcp.get(net, 0) or 0), link_bytes_per_frame=int(link) / len(L))
        r["link_share"] = (r["bytes_per_frame"] * r["fps"] / 1e6 / r["tcp_MBps"]) if r["tcp_MBps"] else 0
    rows.append(r)
base = {(r["net"], r["scene"], r["balance"], r["zlib"]): r for r in rows if r["P"] == 1 and r["status"] == "ok"}
for r in rows:
    b = base.get((r["net"], r["scene"], r["balance"], r["zlib"]))
    if r["status"] == "ok" and b:
        r["task_overhead"] = r["task_cpu_s"] / b["task_cpu_s"] if b["task_cpu_s"] else 0
        r["proc_overhead"] = r["proc_cpu_s"] / b["proc_cpu_s"] if b["proc_cpu_s"] else 0
        r["speedup_fps"] = r["fps"] / b["fps"] if b["fps"] else 0
cols = ["net", "scene", "P", "balance", "zlib", "status", "frames", "fps", "loop_s", "lb", "lb_min",
        "lb_dedicated", "tiles_per_frame", "raw_bytes_per_frame", "bytes_per_frame", "task_cpu_s",
        "proc_cpu_s", "task_overhead", "proc_overhead", "speedup_fps", "tcp_MBps", "link_share", "link_bytes_per_frame"]
fmt = lambda v: ("%.4g" % v) if isinstance(v, float) else str(v)
with open(outf, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(cols)
    for r in rows: w.writerow([fmt(r.get(c, "")) for c in cols])
# Markdown tables for doc/sort-first.md (sortfirst-tables.md next to the CSV).
ok = {(r["net"], r["scene"], r["P"], r["balance"], r["zlib"]): r for r in rows if r["status"] == "ok"}
Ps = sorted({r["P"] for r in rows})
scenes = list(dict.fromkeys(r["scene"] for r in rows))
strats = list(dict.fromkeys(r["balance"] for r in rows if r["zlib"] == 0))
nets = list(dict.fromkeys(r["net"] for r in rows))
zl = max([r["zlib"] for r in rows] + [0])
def cell(k, col, f="%.2f"):
    r = ok.get(k)
    return f % r[col] if r and col in r else "-"
md = []
def table(title, head, lines):
    md.append("**%s**\n" % title)
    md.append("| " + " | ".join(head) + " |")
    md.append("|" + "---|" * len(head))
    md.extend("| " + " | ".join(l) + " |" for l in lines)
    md.append("")
for sc in scenes:
    table("%s: frames per second (frame loop)" % sc, ["net", "balance"] + ["P=%d" % p for p in Ps],
          [[n, b + (" + zlib %d" % z if z else "")] + [cell((n, sc, p, b, z), "fps", "%.1f") for p in Ps]
           for n in nets for (b, z) in [(b, 0) for b in strats] + ([("dynamic", zl)] if zl else [])])
    for n in nets:
        table("%s, %s: LB measured / LB on dedicated nodes" % (sc, n), ["balance"] + ["P=%d" % p for p in Ps],
              [[b] + ["%s / %s" % (cell((n, sc, p, b, 0), "lb"), cell((n, sc, p, b, 0), "lb_dedicated")) for p in Ps]
               for b in strats])
    table("%s: KiB of tiles per frame (dynamic; raw = W x H x 4)" % sc, ["net", "codec"] + ["P=%d" % p for p in Ps],
          [[n, c] + [(lambda r: "%.0f" % (r[col] / 1024) if r else "-")(ok.get((n, sc, p, "dynamic", z))) for p in Ps]
           for n in nets[:1] for (c, col, z) in [("raw", "raw_bytes_per_frame", 0), ("RLE", "bytes_per_frame", 0)] +
           ([("RLE+zlib %d" % zl, "bytes_per_frame", zl)] if zl else [])])
    table("%s: parallel overhead, CPU(P) / CPU(1): node render+encode / whole processes (%s)" % (sc, nets[0]),
          ["balance"] + ["P=%d" % p for p in Ps],
          [[b] + ["%s / %s" % (cell((nets[0], sc, p, b, 0), "task_overhead"), cell((nets[0], sc, p, b, 0), "proc_overhead"))
                  for p in Ps] for b in strats])
md.append("Raw TCP, host 2 to host 1: " + ", ".join("%s %s MB/s" % (k, v) for k, v in tcp.items()))
open(outf.replace(".csv", "-tables.md"), "w").write("\n".join(md) + "\n")
print("wrote %s (%d rows), %s and %s" % (outf, len(rows), tcpout, outf.replace(".csv", "-tables.md")))
PY
if command -v gnuplot >/dev/null; then
  (cd "$out" && gnuplot -e "scenes='$scenes'; nets='$(cut -f1 "$WORK/tcp.tsv" | tr '\n' ' ')'" "$here/scripts/plot-sortfirst.gp") && echo "charts in $out/"
fi
echo "bench-sortfirst: $((SECONDS - t_start)) s"
exit $failed
