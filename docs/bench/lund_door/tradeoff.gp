# Written by `vdtm bench`; `gnuplot tradeoff.gp` in this folder redraws tradeoff.png.
if (!exists("outfile")) outfile = 'tradeoff.png'
set terminal pngcairo size 1200,800 font ',11'
set output outfile
set termoption noenhanced
set grid
set title 'vdtm bench lund_door: leave-one-out, 8 views, 2 cores'
set xlabel 'ms per frame (median of repeats, log scale)'
set ylabel 'PSNR dB over covered pixels (mean over the views)'
set logscale x
set offsets 0, 0, graph 0.08, graph 0.08
set key bottom right
set xrange [26.15:400.4]
set xtics (50, 100, 200)
$modes << EOD
exact 127.6167 20.8483 0
defaults 128.5082 20.8483 0
k1 75.7503 19.5031 0
k2 90.3550 20.8469 0
k8 210.3423 20.6287 0
angle 171.6505 20.8487 0
depth_half 123.7209 20.8413 0
depth_quarter 124.0889 20.8369 0
no_mipmaps 81.9310 20.8218 0
supersample2 250.2342 20.8433 0
weights_vertex 98.4985 20.8824 1
weights_face 91.3865 20.8769 1
weights_subdivided 105.6442 20.8819 0
preselect 121.9220 20.8514 0
preselect4 93.2567 20.7390 0
k2_depth_half 95.8618 20.8396 0
k2_face 54.5183 20.8722 1
k2_subdivided 66.3782 20.8753 1
fast 52.5998 20.8690 1
cheap 58.7838 20.8725 1
cheapest 33.9910 19.4924 1
nearest 39.4874 19.4806 0
average 235.4807 18.1071 0
EOD
$frontier << EOD
33.9910 19.4924
52.5998 20.8690
54.5183 20.8722
58.7838 20.8725
66.3782 20.8753
91.3865 20.8769
98.4985 20.8824
EOD
plot $frontier using 1:2 with linespoints lw 2 lc rgb '#d62728' pt 6 ps 2.2 title 'Pareto frontier', \
     $modes using 2:3 with points pt 7 ps 1.2 lc rgb '#1f77b4' title 'mode', \
     $modes using 2:3:1 with labels left offset 0.9,0.6 font ',10' notitle
