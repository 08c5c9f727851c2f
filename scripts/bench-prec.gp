# Chart of scripts/bench-prec.sh: gnuplot -e "dir='doc/bench'" scripts/bench-prec.gp
# Reads dir/sortlast-zprec.csv (mural-bench-prec -c), writes dir/sortlast-zprec.png: the
# error of the composite against float/off (PSNR of the premultiplied float pixels; the
# exact float runs drawn at 110 dB) against compositing wall time, CPU time and bytes per
# frame, one colour per strategy, labels precision/zlib.
set datafile separator ","
set terminal pngcairo size 1800,650 font "Sans,11" linewidth 1.5
set output dir."/sortlast-zprec.png"
f = dir."/sortlast-zprec.csv"
set grid
set key below horizontal
set samples 2
sel(c, v) = strcol(c) eq v
col(s) = s eq "direct" ? "#1b6ac9" : s eq "bswap" ? "#d9480f" : "#2b8a3e"
psnr(p) = p > 900 ? 110 : p
ptq(q) = q eq "float" ? 7 : q eq "half" ? 5 : 9
lbl(dummy) = strcol(2)."/".strcol(3)
dy(z) = z eq "off" ? 2.6 : z eq "1" ? -2.8 : 5.2
set yrange [55:118]
set ytics add ("exact (float)" 110)
set ylabel "PSNR against float/off (dB, float pixels)"
set multiplot layout 1,3 title "Sort-last pieces, wire precision x zlib: error against cost (mural-bench-prec, built-in volume 512x512, P = 4 in one process, 2 frames; labels for bswap: precision/zlib)"
set logscale x 10
set xlabel "composite wall ms per frame (slowest rank)"
set title "against wall time"
plot for [s in "direct bswap tree"] f using (sel(1, s) ? $4 : 1/0):(psnr($11)):(ptq(strcol(2))) \
       with points pt variable ps 1.5 lc rgb col(s) notitle, \
     for [s in "direct bswap tree"] NaN with points pt 7 ps 1.5 lc rgb col(s) title s, \
     f using (sel(1, "bswap") ? $4 : 1/0):(psnr($11) + dy(strcol(3))):(lbl(0)) with labels font "Sans,8" notitle
set xlabel "composite CPU ms per frame (all ranks)"
set title "against CPU time"
plot for [s in "direct bswap tree"] f using (sel(1, s) ? $5 : 1/0):(psnr($11)):(ptq(strcol(2))) \
       with points pt variable ps 1.5 lc rgb col(s) notitle, \
     for [s in "direct bswap tree"] NaN with points pt 7 ps 1.5 lc rgb col(s) title s, \
     f using (sel(1, "bswap") ? $5 : 1/0):(psnr($11) + dy(strcol(3))):(lbl(0)) with labels font "Sans,8" notitle
unset logscale x
set xlabel "MB sent per frame, all ranks"
set xrange [0:*]
set title "against bytes on the wire"
plot for [s in "direct bswap tree"] f using (sel(1, s) ? $6/1e6 : 1/0):(psnr($11)):(ptq(strcol(2))) \
       with points pt variable ps 1.5 lc rgb col(s) notitle, \
     for [s in "direct bswap tree"] NaN with points pt 7 ps 1.5 lc rgb col(s) title s, \
     f using (sel(1, "bswap") ? $6/1e6 : 1/0):(psnr($11) + dy(strcol(3))):(lbl(0)) with labels font "Sans,8" notitle
unset multiplot
