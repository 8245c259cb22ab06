# Written by `vdtm bench`; `gnuplot tradeoff.gp` in this folder redraws tradeoff.png.
if (!exists("outfile")) outfile = 'tradeoff.png'
set terminal pngcairo size 1200,800 font ',11'
set output outfile
set termoption noenhanced
set grid
set title 'vdtm bench sample_project: held-out, 8 views, 2 cores'
set xlabel 'ms per frame (median of repeats, log scale)'
set ylabel 'PSNR dB over covered pixels (mean over the views)'
set logscale x
set offsets 0, 0, graph 0.08, graph 0.08
set key bottom right
set xrange [9.823:231.2]
set xtics (10, 20, 50, 100, 200)
$modes << EOD
exact 42.1960 23.8314 0
defaults 40.2860 23.8298 0
k1 29.0623 22.9549 0
k2 33.3817 23.7352 0
k8 56.4517 23.3529 0
angle 62.4716 23.8471 1
depth_half 40.3735 23.8440 1
depth_quarter 37.8500 23.8301 0
no_mipmaps 39.6187 23.7703 0
supersample2 144.5052 23.7868 0
weights_vertex 32.4001 23.7101 0
weights_face 25.5815 23.8007 1
weights_subdivided 29.9144 23.8370 1
preselect 30.9284 23.6153 0
preselect4 24.4755 23.2361 0
k2_depth_half 31.4347 23.7447 0
k2_face 20.0363 23.7076 1
k2_subdivided 22.7623 23.7228 1
fast 16.0956 23.3197 1
cheap 20.1326 23.4449 0
cheapest 12.7704 22.6396 1
nearest 16.8297 20.3245 0
average 58.3912 21.1456 0
EOD
$frontier << EOD
12.7704 22.6396
16.0956 23.3197
20.0363 23.7076
22.7623 23.7228
25.5815 23.8007
29.9144 23.8370
40.3735 23.8440
62.4716 23.8471
EOD
plot $frontier using 1:2 with linespoints lw 2 lc rgb '#d62728' pt 6 ps 2.2 title 'Pareto frontier', \
     $modes using 2:3 with points pt 7 ps 1.2 lc rgb '#1f77b4' title 'mode', \
     $modes using 2:3:1 with labels left offset 0.9,0.6 font ',10' notitle
