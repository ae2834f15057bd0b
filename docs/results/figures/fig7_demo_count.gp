set terminal pngcairo size 2300,560 font 'sans,11'
set output 'docs/results/figures/fig7_demo_count.png'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (A)'
set xrange [0:100000]
plot 'docs/results/figures/fig7_demo_count.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig7_demo_count.dat' index 0 using 1:2 with lines lw 2 lc rgb '#d62728' title 'demos\_40 (4 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (C)'
set xrange [0:100000]
plot 'docs/results/figures/fig7_demo_count.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig7_demo_count.dat' index 1 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'demos\_10 (1 run)', \
     'docs/results/figures/fig7_demo_count.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig7_demo_count.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'demos\_40 (3 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Roundabout'
set xrange [0:100000]
plot 'docs/results/figures/fig7_demo_count.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig7_demo_count.dat' index 3 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'demos\_10 (3 runs)', \
     'docs/results/figures/fig7_demo_count.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig7_demo_count.dat' index 4 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'demos\_20 (3 runs)', \
     'docs/results/figures/fig7_demo_count.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig7_demo_count.dat' index 5 using 1:2 with lines lw 2 lc rgb '#d62728' title 'demos\_40 (3 runs)'
unset multiplot
set terminal svg size 2300,560 font 'sans,11'
set output 'docs/results/figures/fig7_demo_count.svg'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (A)'
set xrange [0:100000]
plot 'docs/results/figures/fig7_demo_count.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig7_demo_count.dat' index 0 using 1:2 with lines lw 2 lc rgb '#d62728' title 'demos\_40 (4 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (C)'
set xrange [0:100000]
plot 'docs/results/figures/fig7_demo_count.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig7_demo_count.dat' index 1 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'demos\_10 (1 run)', \
     'docs/results/figures/fig7_demo_count.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig7_demo_count.dat' index 2 using 1:2 with lines lw 2 lc rgb '#d62728' title 'demos\_40 (3 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Roundabout'
set xrange [0:100000]
plot 'docs/results/figures/fig7_demo_count.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig7_demo_count.dat' index 3 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'demos\_10 (3 runs)', \
     'docs/results/figures/fig7_demo_count.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig7_demo_count.dat' index 4 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'demos\_20 (3 runs)', \
     'docs/results/figures/fig7_demo_count.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig7_demo_count.dat' index 5 using 1:2 with lines lw 2 lc rgb '#d62728' title 'demos\_40 (3 runs)'
unset multiplot
