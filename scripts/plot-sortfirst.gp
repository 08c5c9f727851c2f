# Charts of the sort-first benchmark (scripts/bench-sortfirst.sh).  Run in the directory that
# holds sortfirst.csv (the benchmark does: cd doc/bench && gnuplot ../../scripts/plot-sortfirst.gp).
# Writes sortfirst-fps.png, sortfirst-lb.png, sortfirst-bytes.png, sortfirst-overhead.png.
# Columns of sortfirst.csv (1-based): 1 net, 2 scene, 3 P, 4 balance, 5 zlib, 6 status,
# 7 frames, 8 fps, 9 loop_s, 10 lb, 11 lb_min, 12 lb_dedicated, 13 tiles_per_frame,
# 14 raw_bytes_per_frame, 15 bytes_per_frame, 16 task_cpu_s, 17 proc_cpu_s, 18 task_overhead,
# 19 proc_overhead, 20 speedup_fps, 21 tcp_MBps, 22 link_share, 23 link_bytes_per_frame.
# Rows of one series are not adjacent in the CSV, so every series is read through awk, which
# keeps that series' rows (status ok) in P order.

set datafile separator ","
if (!exists("scenes")) scenes = "mesh skewed"   # gnuplot -e "scenes='mesh'" for fewer
ns = words(scenes)
if (!exists("nets")) nets = "loopback netns"     # the fps chart has one column per net
nn = words(nets)
T = (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) ? "pngcairo font 'Sans,11' linewidth 1.5" : "png"
set terminal @T size 1200,(ns > 1 ? 820 : 460)
set logscale x 2
set xrange [0.8:10]
set xtics ("1" 1, "2" 2, "4" 4, "8" 8)
set xlabel "render nodes P"
set grid ytics
set key outside right top vertical Left reverse samplen 2 spacing 1.1

sel(net, scene, bal, z) = sprintf("< awk -F, '$1 == \"%s\" && $2 == \"%s\" && $4 == \"%s\" && $5 == %d && $6 == \"ok\"' sortfirst.csv | sort -t, -k3,3n", net, scene, bal, z)
netname(n) = (n eq "netns") ? "netns, 1 Gbit/s" : "loopback"
strats = "static dynamic adaptive reactive dynamic-g16"
nst = words(strats)
zl = 6

set style line 1 lc rgb "#c0392b" pt 7 ps 1.1
set style line 2 lc rgb "#2471a3" pt 5 ps 1.1
set style line 3 lc rgb "#229954" pt 9 ps 1.3
set style line 4 lc rgb "#8e44ad" pt 11 ps 1.3
set style line 5 lc rgb "#d68910" pt 6 ps 1.1
set style line 6 lc rgb "#555555" pt 13 ps 1.1 dt 2

# --- frames per second --------------------------------------------------------------------
set output "sortfirst-fps.png"
set multiplot layout ns,nn title "Sort-first: frames per second (frame loop only; 2 shared cores)"
set ylabel "frames / s"
set yrange [0:*]
do for [sc in scenes] {
    do for [n in nets] {
        set title sprintf("%s, %s", sc, netname(n))
        plot for [i=1:nst] sel(n, sc, word(strats, i), 0) using 3:8 \
                 with linespoints ls i title word(strats, i), \
             sel(n, sc, "dynamic", zl) using 3:8 \
                 with linespoints ls 6 title "dynamic + zlib"
    }
}
unset multiplot

# --- load balance ---------------------------------------------------------------------------
set output "sortfirst-lb.png"
set multiplot layout ns,2 title "Sort-first: load balance LB = fastest node's CPU time / slowest's (loopback)"
set yrange [0:1.05]
set ylabel "LB (1 = perfect)"
do for [sc in scenes] {
    set title sprintf("%s: measured (shared cores)", sc)
    plot for [i=1:nst] sel("loopback", sc, word(strats, i), 0) using 3:10 \
             with linespoints ls i title word(strats, i)
    set title sprintf("%s: plan replayed on dedicated nodes", sc)
    plot for [i=1:nst] sel("loopback", sc, word(strats, i), 0) using 3:12 \
             with linespoints ls i title word(strats, i)
}
unset multiplot

# --- bytes per frame ------------------------------------------------------------------------
set terminal @T size 1200,480
set output "sortfirst-bytes.png"
set multiplot layout 1,ns title "Sort-first: tile bytes sent per frame (dynamic balancing, loopback)"
set logscale y
set yrange [5:5000]
set key inside top center horizontal
set ylabel "KiB per frame (log scale)"
do for [sc in scenes] {
    set title sc
    plot sel("loopback", sc, "dynamic", 0) using 3:($14 / 1024) \
             with linespoints ls 6 title "raw RGBA (W x H x 4)", \
         sel("loopback", sc, "dynamic", 0) using 3:($15 / 1024) \
             with linespoints ls 2 title "RLE", \
         sel("loopback", sc, "dynamic", zl) using 3:($15 / 1024) \
             with linespoints ls 3 title sprintf("RLE + zlib %d", zl)
}
unset multiplot
set terminal @T size 1200,(ns > 1 ? 820 : 460)
unset logscale y
set key outside right top vertical

# --- parallel overhead ----------------------------------------------------------------------
set output "sortfirst-overhead.png"
set multiplot layout ns,2 title "Sort-first: parallel overhead = CPU time of the P-node run / the P = 1 run (loopback)"
set yrange [0:*]
do for [sc in scenes] {
    set title sprintf("%s: render + encode CPU of the nodes", sc)
    set ylabel "CPU(P) / CPU(1)"
    plot for [i=1:nst] sel("loopback", sc, word(strats, i), 0) using 3:18 \
             with linespoints ls i title word(strats, i), \
         1 with lines lc rgb "#999999" dt 2 notitle
    set title sprintf("%s: whole processes (nodes, collector, launcher)", sc)
    plot for [i=1:nst] sel("loopback", sc, word(strats, i), 0) using 3:19 \
             with linespoints ls i title word(strats, i), \
         1 with lines lc rgb "#999999" dt 2 notitle
}
unset multiplot
