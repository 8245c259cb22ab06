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
set xrange [59.4:592.3]
set xtics (100, 200, 500)
$modes << EOD
exact 171.4771 20.8754 0
defaults 169.7404 20.8754 0
k1 112.2001 19.4993 0
k2 130.4445 20.8784 0
k8 269.9676 20.6438 0
angle 213.1075 20.8743 0
depth_half 160.9751 20.8707 0
depth_quarter 156.7028 20.8736 0
no_mipmaps 146.3466 20.8479 0
supersample2 370.1949 20.8694 0
weights_vertex 149.9107 20.8906 1
weights_face 143.0297 20.8861 1
weights_subdivided 158.3913 20.8901 0
preselect 164.8629 20.8740 0
preselect4 152.6637 20.5833 0
k2_depth_half 122.4002 20.8749 0
k2_face 99.1533 20.8793 1
k2_subdivided 113.4517 20.8814 1
fast 96.2283 20.8762 1
cheap 103.4280 20.8783 0
cheapest 77.2153 19.4983 1
nearest 91.1232 19.4774 0
average 342.7452 18.1037 0
EOD
$frontier << EOD
77.2153 19.4983
96.2283 20.8762
99.1533 20.8793
113.4517 20.8814
143.0297 20.8861
149.9107 20.8906
EOD
plot $frontier using 1:2 with linespoints lw 2 lc rgb '#d62728' pt 6 ps 2.2 title 'Pareto frontier', \
     $modes using 2:3 with points pt 7 ps 1.2 lc rgb '#1f77b4' title 'mode', \
     $modes using 2:3:1 with labels left offset 0.9,0.6 font ',10' notitle
