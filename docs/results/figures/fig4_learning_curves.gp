set terminal pngcairo size 2300,560 font 'sans,11'
set output 'docs/results/figures/fig4_learning_curves.png'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (A)'
set xrange [0:100000]
plot 'docs/results/figures/fig4_learning_curves.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#9467bd' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 0 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'gail (5 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 1 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#ff7f0e' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 2 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'ppo (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 3 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 4 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (4 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (C)'
set xrange [0:100000]
plot 'docs/results/figures/fig4_learning_curves.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#9467bd' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 5 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'gail (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 6 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 6 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 7 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#ff7f0e' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 7 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'ppo (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 8 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 8 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 9 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 9 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (3 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Roundabout'
set xrange [0:100000]
plot 'docs/results/figures/fig4_learning_curves.dat' index 10 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#9467bd' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 10 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'gail (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 11 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 11 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 12 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#ff7f0e' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 12 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'ppo (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 13 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 13 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 14 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 14 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (3 runs)'
unset multiplot
set terminal svg size 2300,560 font 'sans,11'
set output 'docs/results/figures/fig4_learning_curves.svg'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (A)'
set xrange [0:100000]
plot 'docs/results/figures/fig4_learning_curves.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#9467bd' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 0 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'gail (5 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 1 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#ff7f0e' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 2 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'ppo (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 3 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 4 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (4 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (C)'
set xrange [0:100000]
plot 'docs/results/figures/fig4_learning_curves.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#9467bd' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 5 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'gail (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 6 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 6 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 7 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#ff7f0e' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 7 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'ppo (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 8 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 8 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (4 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 9 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 9 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (3 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Roundabout'
set xrange [0:100000]
plot 'docs/results/figures/fig4_learning_curves.dat' index 10 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#9467bd' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 10 using 1:2 with lines lw 2 lc rgb '#9467bd' title 'gail (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 11 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 11 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 12 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#ff7f0e' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 12 using 1:2 with lines lw 2 lc rgb '#ff7f0e' title 'ppo (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 13 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 13 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (3 runs)', \
     'docs/results/figures/fig4_learning_curves.dat' index 14 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig4_learning_curves.dat' index 14 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (3 runs)'
unset multiplot
