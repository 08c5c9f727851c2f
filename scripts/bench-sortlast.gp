# Charts of scripts/bench-sortlast.sh: gnuplot -e "dir='doc/bench'" scripts/bench-sortlast.gp
# Reads dir/sortlast-{compose,bytes,e2e,precision}.csv, writes dir/sortlast-*.png.  Rows are
# picked with awk (rows(FILE, CONDITION)), so the points of one series are joined by lines.
set datafile separator ","
set terminal pngcairo size 1600,600 font "Sans,11" linewidth 1.5
set grid
set key below horizontal maxcols 3 width 2
set logscale x 2
set xtics ("2" 2, "4" 4, "8" 8)
set xrange [1.8:9]
sel(c, v) = strcol(c) eq v
rows(file, cond) = sprintf("< awk -F, 'NR > 1 && %s' %s", cond, file)
q(v) = "\"".v."\""
strat(s) = s eq "direct" ? 1 : s eq "bswap" ? 2 : 3
set style line 1 lc rgb "#1b6ac9" pt 7 ps 1.3
set style line 2 lc rgb "#d9480f" pt 5 ps 1.3
set style line 3 lc rgb "#2b8a3e" pt 9 ps 1.5
set style line 4 lc rgb "#1b6ac9" pt 6 ps 1.3 dt 2
set style line 5 lc rgb "#d9480f" pt 4 ps 1.3 dt 2
set style line 6 lc rgb "#2b8a3e" pt 8 ps 1.5 dt 2
set style line 7 lc rgb "#1b6ac9" pt 1 ps 1.5 dt 3
set style line 8 lc rgb "#d9480f" pt 2 ps 1.5 dt 3
set style line 9 lc rgb "#2b8a3e" pt 3 ps 1.5 dt 3

# ---- compositing CPU time per strategy against P, one panel per size ----
set output dir."/sortlast-compose-time.png"
set multiplot layout 1,3 title "Compositing one frame in one process (mural-bench-compose, P threads, RGBA8 + depth, RLE wire): CPU time summed over the P ranks"
set logscale y 10
set xlabel "P (ranks)"
set ylabel "CPU ms per frame, all ranks"
f = dir."/sortlast-compose.csv"
do for [n in "512 1024 2048"] {
  set title n."x".n
  plot for [s in "direct bswap tree"] rows(f, "$2 == ".n." && $3 == ".q("dense")." && $4 == ".q(s)." && $5 == ".q("rle")) \
         using 1:(1000*$12) with linespoints ls strat(s) title s.", dense images", \
       for [s in "direct bswap tree"] rows(f, "$2 == ".n." && $3 == ".q("sparse")." && $4 == ".q(s)." && $5 == ".q("rle")) \
         using 1:(1000*$12) with linespoints ls strat(s)+3 title s.", sparse images"
}
unset multiplot
unset logscale y

# ---- bytes per rank against the theoretical minimum ----
set output dir."/sortlast-bytes.png"
set multiplot layout 1,2 title "Bytes sent per rank for one 1024x1024 frame, in frames of 8-byte pixels (mural-bench-compose, RLE wire); lines: theoretical minimum for dense images"
f = dir."/sortlast-bytes.csv"
set ylabel "bytes per rank / (W H 8)"
set yrange [0:1.15]
set key below horizontal maxcols 3 width 1
set title "dense: every rank a full frame"
plot 1 with lines lc rgb "black" dt 3 title "min, busiest rank (every strategy): 1", \
     (x-1)*(x+1)/x**2 with lines lc rgb "#1b6ac9" title "min mean, direct and bswap: (P-1)(P+1)/P^2", \
     (x-1)/x with lines lc rgb "#2b8a3e" title "min mean, tree: (P-1)/P", \
     for [s in "direct bswap tree"] f \
       using 1:((sel(2, "1024") && sel(3, "dense") && sel(4, s) && sel(5, "rle")) ? $7 : 1/0) \
       with points ls strat(s) title s.", measured mean", \
     for [s in "direct bswap tree"] f \
       using ($1*1.04):((sel(2, "1024") && sel(3, "dense") && sel(4, s) && sel(5, "rle")) ? $6 : 1/0) \
       with points ls strat(s)+3 title s.", measured busiest"
set title "sparse: one disk per rank in its cell of a P-cell grid"
plot (x-1)*(x+1)/x**2 with lines lc rgb "#1b6ac9" title "dense min mean, direct and bswap", \
     (x-1)/x with lines lc rgb "#2b8a3e" title "dense min mean, tree", \
     for [s in "direct bswap tree"] rows(f, "$2 == 1024 && $3 == ".q("sparse")." && $4 == ".q(s)." && $5 == ".q("rle")) \
       using 1:7 with linespoints ls strat(s) title s.", mean", \
     for [s in "direct bswap tree"] rows(f, "$2 == 1024 && $3 == ".q("sparse")." && $4 == ".q(s)." && $5 == ".q("rle")) \
       using 1:6 with linespoints ls strat(s)+3 title s.", busiest"
unset multiplot
set yrange [*:*]

# ---- end-to-end frame time, loopback against 1 Gbit/s and 100 Mbit/s ----
set output dir."/sortlast-e2e.png"
set multiplot layout 1,3 title "mural render volume --mode sort-last --precision float, 512x512, P nodes across daemons (2 shared cores: the render CPU of all nodes shares them)"
f = dir."/sortlast-e2e.csv"
set key below horizontal maxcols 3 width 1
set title "steady frame time (solid loopback, dashed 1 Gbit/s, dotted 100 Mbit/s)"
set ylabel "ms per frame"
set yrange [0:*]
plot for [s in "direct bswap tree"] rows(f, "$1 == ".q("lo")." && $3 == ".q(s)) \
       using 2:(1000*$4) with linespoints ls strat(s) title s." lo", \
     for [s in "direct bswap tree"] rows(f, "$1 == ".q("1g")." && $3 == ".q(s)) \
       using 2:(1000*$4) with linespoints ls strat(s)+3 title s." 1G", \
     for [s in "direct bswap tree"] rows(f, "$1 == ".q("100m")." && $3 == ".q(s)) \
       using 2:(1000*$4) with linespoints ls strat(s)+6 title s." 100M"
set title "CPU per node per frame (loopback runs)"
set ylabel "CPU ms"
set logscale y 10
set yrange [*:*]
plot for [s in "direct bswap tree"] rows(f, "$1 == ".q("lo")." && $3 == ".q(s)) \
       using 2:(1000*$6) with linespoints ls strat(s) title s.", composite", \
     rows(f, "$1 == ".q("lo")." && $3 == ".q("bswap")) using 2:(1000*$5) with linespoints lc rgb "black" pt 3 title "render (bswap run)"
unset logscale y
set title "bytes sent per node per frame (solid mean, dashed busiest)"
set ylabel "MB"
set yrange [0:*]
plot for [s in "direct bswap tree"] rows(f, "$1 == ".q("lo")." && $3 == ".q(s)) \
       using 2:($8/1e6) with linespoints ls strat(s) title s.", mean", \
     for [s in "direct bswap tree"] rows(f, "$1 == ".q("lo")." && $3 == ".q(s)) \
       using 2:($9/1e6) with linespoints ls strat(s)+3 title s.", busiest"
unset multiplot
set yrange [*:*]

# ---- error against time for precision and zlib ----
set output dir."/sortlast-precision.png"
set terminal pngcairo size 1400,1000 font "Sans,11" linewidth 1.5
set multiplot layout 2,2 title "Wire precision and zlib, P = 4, bswap: PSNR of frame 0 against the one-node mural-render\n(labels: precision/zlib level (max abs difference in 8-bit steps))"
unset logscale x
set xtics autofreq
set xrange [*:*]
set yrange [60:112]
f = dir."/sortlast-precision.csv"
set ylabel "PSNR (dB)"
unset key
lbl(i) = strcol(4)."/".strcol(5)." (".strcol(16).")"
ptq(q) = q eq "float" ? 7 : q eq "half" ? 5 : 9
dy(z) = z eq "off" ? 1.8 : z eq "1" ? -2.2 : 3.8
set xlabel "composite CPU ms per frame, summed over the nodes"
set title "against composite CPU (loopback)"
plot f using (sel(1, "lo") ? 1000*$9 : 1/0):15:(ptq(strcol(4))) with points pt variable ps 1.6 lc rgb "#d9480f", \
     f using (sel(1, "lo") ? 1000*$9 : 1/0):($15+dy(strcol(5))):(lbl(0)) with labels font "Sans,9"
set xlabel "MB sent per frame, all nodes (the same on every network)"
set title "against bytes on the wire (loopback run)"
plot f using (sel(1, "lo") ? $12/1e6 : 1/0):15:(ptq(strcol(4))) with points pt variable ps 1.6 lc rgb "#555555", \
     f using (sel(1, "lo") ? $12/1e6 : 1/0):($15+dy(strcol(5))):(lbl(0)) with labels font "Sans,9"
set xlabel "ms per frame"
do for [net in "1g 100m"] {
  set title "against steady frame time, ".(net eq "1g" ? "1 Gbit/s" : "100 Mbit/s")." netns"
  plot f using (sel(1, net) ? 1000*$6 : 1/0):15:(ptq(strcol(4))) with points pt variable ps 1.6 lc rgb "#1b6ac9", \
       f using (sel(1, net) ? 1000*$6 : 1/0):($15+dy(strcol(5))):(lbl(0)) with labels font "Sans,9"
}
unset multiplot
