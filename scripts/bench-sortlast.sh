#!/usr/bin/env bash
# Sort-last benchmark (issue 6; a benchmark, not a test).  Writes doc/bench/sortlast-*.csv and
# the gnuplot charts doc/bench/sortlast-*.png:
#   (a) compose:   build/bench/mural-bench-compose -l (P = 2, 4, 8 threads of one process;
#                  512^2, 1024^2, 2048^2; every strategy and wire codec): CPU and wall time of
#                  one composite, bytes sent per rank, and the theoretical minimum bytes;
#   (b) e2e:       `mural render volume --mode sort-last` across real daemons, P = 2, 4, 8,
#                  every strategy, on loopback (net "lo") and on netns testbeds shaped to
#                  1 Gbit/s ("1g") and 100 Mbit/s ("100m"), one host per task:
#                  steady frame time = (T(F frames) - T(2 frames)) / (F - 2), T the run time
#                  the launcher reports (so setup cancels), per-node render/composite CPU and
#                  bytes from --stats;
#   (c) precision: P = 4, bswap, precision float|half|u8 x zlib off|1|6 on the same networks:
#                  frame 0 against the one-node `mural-render volume --frame 0` (mural-imgdiff:
#                  rmse, psnr, max_abs) against frame time and composite CPU.
# Usage: scripts/bench-sortlast.sh [--quick] [--no-netns] [--out DIR]
#   --quick     1 repetition in (a), 4 frames per run (a smoke run, figures not for the doc)
#               (default: 2 repetitions, 10 frames per run)
#   --no-netns  loopback only (the netns testbed needs root and iproute2)
# Bounded: every run has a timeout and the whole script is stopped after 8.5 minutes
# (and then cleans up).  Daemons (on
# 127.0.0.1:7861..7865) and namespaces (msl1g-*, msl100m-*) are this script's own and are removed on exit,
# also on failure or ^C; only pids this script started are signalled.  Each heavy measurement
# runs under `flock /tmp/mural-bench.lock` so parallel benchmarks do not share the CPUs.
set -eu
# the whole-run bound: timeout signals this script's process group after 8.5 minutes; the EXIT
# trap below then stops the daemons and removes the namespaces
if [ -z "${SLB_BOUNDED:-}" ]; then SLB_BOUNDED=1 exec timeout 510 "$0" "$@"; fi
here=$(cd "$(dirname "$0")/.." && pwd)
bin=$here/build/bin
bench=$here/build/bench
out=$here/doc/bench
reps=2 frames=10 netns=1
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) reps=1; frames=4; shift;;
    --no-netns) netns=0; shift;;
    --out) out=$2; shift 2;;
    *) sed -n '2,22p' "$0" >&2; exit 2;;
  esac
done
[ -x "$bench/mural-bench-compose" ] || { echo "bench-sortlast: $bench/mural-bench-compose missing (run make benches)" >&2; exit 1; }
for t in mural murald ../libexec/mural/mural-node mural-render mural-imgdiff; do
  [ -x "$bin/$t" ] || { echo "bench-sortlast: $bin/$t missing (run make -j2)" >&2; exit 1; }
done
if [ "$netns" = 1 ] && { [ "$(id -u)" != 0 ] || ! command -v ip > /dev/null; }; then
  echo "bench-sortlast: not root or no iproute2: netns runs skipped" >&2; netns=0
fi
mkdir -p "$out"
work=$(mktemp -d /tmp/slbench.XXXXXX)
lock=/tmp/mural-bench.lock
lo_run=$work/lo
# netns-cluster.sh keeps a testbed's state in $MURAL_RUN/netns-$MURAL_NETNS
ns() { MURAL_RUN=$work/ns-$1 MURAL_NETNS=msl$1 "$here/scripts/netns-cluster.sh" "${@:2}"; }
nsdir() { echo "$work/ns-$1/netns-msl$1"; }
lo_up=0 ns_up=""
cleanup() {
  set +e
  [ "$lo_up" = 1 ] && MURAL_RUN=$lo_run "$here/scripts/local-cluster.sh" down > /dev/null
  for r in $ns_up; do ns "$r" down > /dev/null & done   # in parallel: ~2 s a daemon
  wait
  rm -rf "$work"
}
trap cleanup EXIT
trap 'echo "bench-sortlast: interrupted" >&2; exit 130' INT TERM
t_start=$(date +%s)

# ---- (a) compositing in one process ----
echo "(a) mural-bench-compose -l $reps" >&2
flock "$lock" timeout 300 "$bench/mural-bench-compose" -l "$reps" > "$work/compose.csv"
# every CSV is written in $work and copied to $out only when the whole run has succeeded,
# so a run stopped by the bound or a failure leaves the previous results intact
cp "$work/compose.csv" "$work/sortlast-compose.csv"
# theoretical minimum bytes per rank, in frames (S = W*H*8 bytes; dense full-frame images):
#   direct, bswap (P a power of two): busiest rank (P-1)/P + 1/P = 1, mean (P-1)(P+1)/P^2
#   tree (binary-tree compositing, no separate compositors): busiest 1, mean (P-1)/P
python3 - "$work/compose.csv" > "$work/sortlast-bytes.csv" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print("P,size,images,strategy,wire,max_frac,mean_frac,min_max_frac,min_mean_frac")
for r in rows:
    P, n = int(r["P"]), int(r["size"])
    S = 8.0 * n * n
    mn = (P - 1) / P if r["strategy"] == "tree" else (P - 1) * (P + 1) / P**2
    print("%d,%d,%s,%s,%s,%.4f,%.4f,%.4f,%.4f" % (P, n, r["images"], r["strategy"], r["wire"],
          int(r["max_bytes_per_rank"]) / S, int(r["mean_bytes_per_rank"]) / S, 1.0, mn))
EOF

# ---- (b), (c) across daemons ----
"$bin/mural-render" volume --frame 0 -o "$work/ref.png" > /dev/null
stats_py=$work/stats.py
cat > "$stats_py" <<'EOF'
# stats.py JSONL FRAMES T_FULL T_SHORT: the steady frame time (T_FULL - T_SHORT) / (FRAMES - 2)
# and per-node means over the frames of the full run, as CSV fields
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
F = int(sys.argv[2])
ft = (float(sys.argv[3]) - float(sys.argv[4])) / (F - 2)
nodes = [n for l in lines for n in l["nodes"]]
k = len(nodes)
P = len(lines[0]["nodes"])
per_frame = lambda key: sum(n[key] for n in nodes) / len(lines)
print("%.4f,%.5f,%.5f,%.5f,%d,%d,%d,%d" % (
    ft, sum(n["render_cpu_s"] for n in nodes) / k, sum(n["compose_cpu_s"] for n in nodes) / k,
    per_frame("compose_cpu_s"), per_frame("bytes_sent") / P,
    max(n["bytes_sent"] for n in nodes), per_frame("bytes_sent"),
    max(n["data_bytes"] for n in nodes)))
EOF
# mural_run NET DIR FRAMES ARGS...: one launcher run; prints the run time it reports
mural_run() {
  local net=$1 d=$2 nf=$3; shift 3
  local args=(render volume --mode sort-last "$@" --orbit "y:0:90:$nf" --timeout 60 --quiet
              -o "$d/%04d.png" --stats "$d.jsonl")
  if [ "$net" = lo ]; then
    MURAL_RUN=$lo_run flock "$lock" timeout 120 "$bin/mural" "${args[@]}" 2> "$d.log"
  else
    # what `netns-cluster.sh exec` does: the launcher runs in the testbed's host 0
    flock "$lock" timeout 120 ip netns exec "msl$net-h0" "$bin/mural" "${args[@]}" \
      --hostfile "$(nsdir "$net")/hosts" --secret "$(nsdir "$net")/secret" 2> "$d.log"
  fi || { cat "$d.log" >&2; echo "bench-sortlast: $net $* failed" >&2; exit 1; }
  sed -n 's/^mural: [0-9]* frames in \([0-9.]*\) s.*/\1/p' "$d.log"
}
# one_run NET P STRATEGY PRECISION ZLIB -> prints the CSV fields of stats.py
one_run() {
  local net=$1 d=$work/r-$1-$2-$3-$4-$5
  local opt=(--nodes "$2" --compose "$3" --precision "$4")
  [ "$5" != off ] && opt+=(--zlib "$5")
  local ts tf
  ts=$(mural_run "$net" "$d-short" 2 "${opt[@]}") || exit 1
  tf=$(mural_run "$net" "$d" "$frames" "${opt[@]}") || exit 1
  python3 "$stats_py" "$d.jsonl" "$frames" "$tf" "$ts"
}
imgerr() {   # imgerr NET P STRATEGY PRECISION ZLIB -> rmse,psnr,max_abs of frame 0
  "$bin/mural-imgdiff" "$work/r-$1-$2-$3-$4-$5/0000.png" "$work/ref.png" --max-diff 255 |
    awk '{ p = $4; if (p == "inf") p = 200; printf "%s,%s,%s\n", $2, p, $6 }'
}
nets=lo
MURAL_RUN=$lo_run "$here/scripts/local-cluster.sh" up 5 --base-port 7861 > /dev/null; lo_up=1
if [ "$netns" = 1 ]; then
  for r in 1g 100m; do
    ns_up="$ns_up $r"
    ns "$r" up 9 --rate "$(echo "$r" | sed 's/g$/gbit/; s/m$/mbit/')" > /dev/null
  done
  ns_up=${ns_up# }
  nets="lo 1g 100m"
fi
e2e=$work/sortlast-e2e.csv
echo "net,P,strategy,frame_s,render_cpu_node_s,compose_cpu_node_s,compose_cpu_frame_s,bytes_node,bytes_max_node,bytes_frame,data_bytes_max" > "$e2e"
for net in $nets; do
  for p in 2 4 8; do
    for c in direct bswap tree; do
      echo "(b) $net P=$p $c" >&2
      f=$(one_run "$net" "$p" "$c" float off) || exit 1
      echo "$net,$p,$c,$f" >> "$e2e"
    done
  done
done
prec=$work/sortlast-precision.csv
echo "net,P,strategy,precision,zlib,frame_s,render_cpu_node_s,compose_cpu_node_s,compose_cpu_frame_s,bytes_node,bytes_max_node,bytes_frame,data_bytes_max,rmse,psnr,max_abs" > "$prec"
for net in $nets; do
  for q in float half u8; do
    for z in off 1 6; do
      echo "(c) $net P=4 bswap $q zlib $z" >&2
      f=$(one_run "$net" 4 bswap "$q" "$z") || exit 1
      e=$(imgerr "$net" 4 bswap "$q" "$z") || exit 1
      echo "$net,4,bswap,$q,$z,$f,$e" >> "$prec"
    done
  done
done

# ---- charts ----
cp "$work"/sortlast-*.csv "$out/"
if command -v gnuplot > /dev/null; then
  gnuplot -e "dir='$out'" "$here/scripts/bench-sortlast.gp" ||
    echo "bench-sortlast: gnuplot failed (with --no-netns the netns panels have no data)" >&2
else
  echo "bench-sortlast: no gnuplot, charts not drawn" >&2
fi
echo "bench-sortlast: done in $(( $(date +%s) - t_start )) s; CSV and charts in $out" >&2
