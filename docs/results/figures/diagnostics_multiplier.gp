set terminal pngcairo size 2300,560 font 'sans,11'
set output 'docs/results/figures/diagnostics_multiplier.png'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'lambda (PC), temperature (SAC)'
set autoscale y
set grid
set key below
set title 'Left turn (A): lambda / temperature'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_multiplier.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (4 runs)', \
     'docs/results/figures/diagnostics_multiplier.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 1 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (4 runs)'
set xlabel 'environment steps'
set ylabel 'lambda (PC), temperature (SAC)'
set autoscale y
set grid
set key below
set title 'Left turn (C): lambda / temperature'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_multiplier.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 2 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/diagnostics_multiplier.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 3 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (4 runs)'
set xlabel 'environment steps'
set ylabel 'lambda (PC), temperature (SAC)'
set autoscale y
set grid
set key below
set title 'Roundabout: lambda / temperature'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_multiplier.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 4 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/diagnostics_multiplier.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 5 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (3 runs)'
unset multiplot
set terminal svg size 2300,560 font 'sans,11'
set output 'docs/results/figures/diagnostics_multiplier.svg'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'lambda (PC), temperature (SAC)'
set autoscale y
set grid
set key below
set title 'Left turn (A): lambda / temperature'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_multiplier.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (4 runs)', \
     'docs/results/figures/diagnostics_multiplier.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 1 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (4 runs)'
set xlabel 'environment steps'
set ylabel 'lambda (PC), temperature (SAC)'
set autoscale y
set grid
set key below
set title 'Left turn (C): lambda / temperature'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_multiplier.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 2 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/diagnostics_multiplier.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 3 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (4 runs)'
set xlabel 'environment steps'
set ylabel 'lambda (PC), temperature (SAC)'
set autoscale y
set grid
set key below
set title 'Roundabout: lambda / temperature'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_multiplier.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 4 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/diagnostics_multiplier.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#2ca02c' notitle, 'docs/results/figures/diagnostics_multiplier.dat' index 5 using 1:2 with lines lw 2 lc rgb '#2ca02c' title 'sac (3 runs)'
unset multiplot
