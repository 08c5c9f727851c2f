#!/usr/bin/env python3
"""Draws a `mural render --trace` file as a timeline PNG with gnuplot (for doc/; Perfetto or
chrome://tracing show the same file interactively).

    scripts/plot-trace.py TRACE.json OUT.png [FROM_S TO_S] [TITLE]

One row per track (master, collector, nodes, writer threads), one box per stage, coloured by
stage; FROM_S..TO_S (seconds since the launcher started) selects a window."""
import json
import subprocess
import sys

COLOURS = {"render": "#4c72b0", "composite": "#dd8452", "encode": "#55a868", "send": "#c44e52",
           "wait": "#dddddd", "collect": "#8172b3", "finish": "#937860", "decode": "#da8bc3",
           "deliver": "#8c8c8c", "write": "#ccb974", "plan": "#64b5cd", "partition": "#2f4b7c"}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    ev = json.load(open(sys.argv[1]))["traceEvents"]
    names = {e["tid"]: e["args"]["name"] for e in ev if e.get("name") == "thread_name"}
    boxes = [e for e in ev if e.get("ph") == "X"]
    lo = float(sys.argv[3]) if len(sys.argv) > 4 else min(e["ts"] for e in boxes) / 1e6
    hi = float(sys.argv[4]) if len(sys.argv) > 4 else max(e["ts"] + e["dur"] for e in boxes) / 1e6
    title = sys.argv[5] if len(sys.argv) > 5 else "mural render --trace"
    tids = sorted({e["tid"] for e in boxes})
    row = {t: len(tids) - 1 - i for i, t in enumerate(tids)}
    g = ["set terminal pngcairo size 1100,%d font 'sans,10'" % (120 + 34 * len(tids)),
         "set output '%s'" % sys.argv[2], "set title \"%s\"" % title.replace('"', "'"),
         "set xrange [%f:%f]" % (lo, hi), "set yrange [-0.6:%f]" % (len(tids) - 0.4),
         "set xlabel 'seconds since the launcher started'", "unset key", "set grid x"]
    g.append("set ytics (%s)" % ", ".join('"%s" %d' % (names.get(t, str(t)), row[t]) for t in tids))
    n = 0
    for e in boxes:
        t0, t1 = e["ts"] / 1e6, (e["ts"] + e["dur"]) / 1e6
        if t1 < lo or t0 > hi:
            continue
        y = row[e["tid"]]
        n += 1
        g.append("set object %d rect from %f,%f to %f,%f fc rgb '%s' fs solid 1.0 noborder"
                 % (n, t0, y - 0.35, max(t1, t0 + (hi - lo) * 1e-4), y + 0.35,
                    COLOURS.get(e["name"], "#000000")))
    # the legend: one dummy line per stage present
    present = [s for s in COLOURS if any(e["name"] == s for e in boxes)]
    g.append("set key outside right top")
    g.append("plot " + ", ".join("NaN with boxes fs solid lc rgb '%s' title '%s'" % (COLOURS[s], s)
                                 for s in present))
    subprocess.run(["gnuplot"], input="\n".join(g) + "\n", text=True, check=True)


if __name__ == "__main__":
    main()
