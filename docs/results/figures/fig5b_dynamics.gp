set terminal pngcairo size 700,760 font 'sans,11'
set output 'docs/results/figures/fig5b_dynamics.png'
set multiplot layout 3,1 title '(b) value penalty, conservative expert, left turn, seed 0, test flow 0'
set grid
set xlabel 'time (s)'
set ylabel 'speed (m/s)'
plot 'docs/results/figures/fig5b_dynamics.dat' using 1:2 with lines lw 2 lc rgb '#1f77b4' notitle
set ylabel 'acceleration (m/s^2)'
plot 'docs/results/figures/fig5b_dynamics.dat' using 1:3 with lines lw 2 lc rgb '#d62728' notitle
set ylabel 'curvature (1/m)'
plot 'docs/results/figures/fig5b_dynamics.dat' using 1:4 with lines lw 2 lc rgb '#2ca02c' notitle
unset multiplot
set terminal svg size 700,760 font 'sans,11'
set output 'docs/results/figures/fig5b_dynamics.svg'
set multiplot layout 3,1 title '(b) value penalty, conservative expert, left turn, seed 0, test flow 0'
set grid
set xlabel 'time (s)'
set ylabel 'speed (m/s)'
plot 'docs/results/figures/fig5b_dynamics.dat' using 1:2 with lines lw 2 lc rgb '#1f77b4' notitle
set ylabel 'acceleration (m/s^2)'
plot 'docs/results/figures/fig5b_dynamics.dat' using 1:3 with lines lw 2 lc rgb '#d62728' notitle
set ylabel 'curvature (1/m)'
plot 'docs/results/figures/fig5b_dynamics.dat' using 1:4 with lines lw 2 lc rgb '#2ca02c' notitle
unset multiplot
