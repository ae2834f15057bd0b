set terminal pngcairo size 2300,560 font 'sans,11'
set output 'docs/results/figures/fig6_prior_uncertainty.png'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (A)'
set xrange [0:100000]
plot 'docs/results/figures/fig6_prior_uncertainty.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 0 using 1:2 with lines lw 2 lc rgb '#d62728' title 'ensemble (4 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (C)'
set xrange [0:100000]
plot 'docs/results/figures/fig6_prior_uncertainty.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'ensemble (3 runs)', \
     'docs/results/figures/fig6_prior_uncertainty.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 2 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'fixed\_sigma (2 runs)', \
     'docs/results/figures/fig6_prior_uncertainty.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 3 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'gaussian (2 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Roundabout'
set xrange [0:100000]
plot 'docs/results/figures/fig6_prior_uncertainty.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 4 using 1:2 with lines lw 2 lc rgb '#d62728' title 'ensemble (3 runs)', \
     'docs/results/figures/fig6_prior_uncertainty.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 5 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'fixed\_sigma (3 runs)', \
     'docs/results/figures/fig6_prior_uncertainty.dat' index 6 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 6 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'gaussian (3 runs)'
unset multiplot
set terminal svg size 2300,560 font 'sans,11'
set output 'docs/results/figures/fig6_prior_uncertainty.svg'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (A)'
set xrange [0:100000]
plot 'docs/results/figures/fig6_prior_uncertainty.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 0 using 1:2 with lines lw 2 lc rgb '#d62728' title 'ensemble (4 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Left turn (C)'
set xrange [0:100000]
plot 'docs/results/figures/fig6_prior_uncertainty.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'ensemble (3 runs)', \
     'docs/results/figures/fig6_prior_uncertainty.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 2 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'fixed\_sigma (2 runs)', \
     'docs/results/figures/fig6_prior_uncertainty.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 3 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'gaussian (2 runs)'
set xlabel 'environment steps'
set ylabel 'success rate (last 20 episodes)'
set yrange [0:1]
set grid
set key below
set title 'Roundabout'
set xrange [0:100000]
plot 'docs/results/figures/fig6_prior_uncertainty.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 4 using 1:2 with lines lw 2 lc rgb '#d62728' title 'ensemble (3 runs)', \
     'docs/results/figures/fig6_prior_uncertainty.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 5 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'fixed\_sigma (3 runs)', \
     'docs/results/figures/fig6_prior_uncertainty.dat' index 6 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/fig6_prior_uncertainty.dat' index 6 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'gaussian (3 runs)'
unset multiplot
