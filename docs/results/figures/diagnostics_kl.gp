set terminal pngcairo size 2300,560 font 'sans,11'
set output 'docs/results/figures/diagnostics_kl.png'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'KL (batch mean)'
set autoscale y
set grid
set key below
set title 'Left turn (A): KL(agent || prior)'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_kl.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_kl.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (4 runs)', \
     'docs/results/figures/diagnostics_kl.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/diagnostics_kl.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (4 runs)'
set xlabel 'environment steps'
set ylabel 'KL (batch mean)'
set autoscale y
set grid
set key below
set title 'Left turn (C): KL(agent || prior)'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_kl.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_kl.dat' index 2 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/diagnostics_kl.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/diagnostics_kl.dat' index 3 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (3 runs)'
set xlabel 'environment steps'
set ylabel 'KL (batch mean)'
set autoscale y
set grid
set key below
set title 'Roundabout: KL(agent || prior)'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_kl.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_kl.dat' index 4 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/diagnostics_kl.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/diagnostics_kl.dat' index 5 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (3 runs)'
unset multiplot
set terminal svg size 2300,560 font 'sans,11'
set output 'docs/results/figures/diagnostics_kl.svg'
set multiplot layout 1,3
set xlabel 'environment steps'
set ylabel 'KL (batch mean)'
set autoscale y
set grid
set key below
set title 'Left turn (A): KL(agent || prior)'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_kl.dat' index 0 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_kl.dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (4 runs)', \
     'docs/results/figures/diagnostics_kl.dat' index 1 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/diagnostics_kl.dat' index 1 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (4 runs)'
set xlabel 'environment steps'
set ylabel 'KL (batch mean)'
set autoscale y
set grid
set key below
set title 'Left turn (C): KL(agent || prior)'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_kl.dat' index 2 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_kl.dat' index 2 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/diagnostics_kl.dat' index 3 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/diagnostics_kl.dat' index 3 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (3 runs)'
set xlabel 'environment steps'
set ylabel 'KL (batch mean)'
set autoscale y
set grid
set key below
set title 'Roundabout: KL(agent || prior)'
set xrange [0:99999]
plot 'docs/results/figures/diagnostics_kl.dat' index 4 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#1f77b4' notitle, 'docs/results/figures/diagnostics_kl.dat' index 4 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'policy\_constraint (3 runs)', \
     'docs/results/figures/diagnostics_kl.dat' index 5 using 1:3:4 with filledcurves fs transparent solid 0.2 noborder lc rgb '#d62728' notitle, 'docs/results/figures/diagnostics_kl.dat' index 5 using 1:2 with lines lw 2 lc rgb '#d62728' title 'value\_penalty (3 runs)'
unset multiplot
