# Written by `vdtm bench`; `gnuplot scaling.gp` in this folder redraws scaling.png.
if (!exists("outfile")) outfile = 'scaling.png'
set terminal pngcairo size 1400,600 font ',11'
set output outfile
set termoption noenhanced
set grid
$photos_exact << EOD
0.0768 12 7.4761
0.0768 24 10.3462
0.0768 48 16.9071
0.0768 96 35.6773
EOD
$photos_preselect << EOD
0.0768 12 6.9619
0.0768 24 7.7528
0.0768 48 8.7488
0.0768 96 9.5032
EOD
$pixels_exact << EOD
0.2498 24 36.6407
0.4994 24 65.0476
1.0002 24 119.4994
2.0004 24 228.0850
3.9992 24 986.8266
EOD
$pixels_preselect << EOD
0.2498 24 26.9111
0.4994 24 47.2950
1.0002 24 85.5968
2.0004 24 163.5343
3.9992 24 856.3158
EOD
set multiplot layout 1,2 title 'vdtm bench: scaling'
set key top left
set ylabel 'ms per frame (median)'
set xlabel 'photos in the capture'
plot $photos_exact using 2:3 with linespoints lw 2 pt 7 title 'exact', \
     $photos_preselect using 2:3 with linespoints lw 2 pt 7 title 'preselect'
set xlabel 'output megapixels'
plot $pixels_exact using 1:3 with linespoints lw 2 pt 7 title 'exact', \
     $pixels_preselect using 1:3 with linespoints lw 2 pt 7 title 'preselect'
unset multiplot
