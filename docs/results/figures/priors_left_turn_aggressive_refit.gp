set terminal pngcairo size 760,380 font 'sans,10'
set output 'docs/results/figures/priors_left_turn_aggressive_refit.png'
set title 'Left turn (A): the refit on 36 demonstrations: NLL by epoch (solid held-out, dashed train)'
set grid
set xlabel 'epoch'
set ylabel 'NLL (the networks'' own std)'
set key below horizontal reverse Left
plot 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:3 with lines lw 2 lc rgb '#1f77b4' title 'member 0', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:2 with lines dt 2 lw 1 lc rgb '#1f77b4' notitle, 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:5 with lines lw 2 lc rgb '#d62728' title 'member 1', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:4 with lines dt 2 lw 1 lc rgb '#d62728' notitle, 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:7 with lines lw 2 lc rgb '#2ca02c' title 'member 2', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:6 with lines dt 2 lw 1 lc rgb '#2ca02c' notitle, 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:9 with lines lw 2 lc rgb '#9467bd' title 'member 3', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:8 with lines dt 2 lw 1 lc rgb '#9467bd' notitle, 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:11 with lines lw 2 lc rgb '#ff7f0e' title 'member 4', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:10 with lines dt 2 lw 1 lc rgb '#ff7f0e' notitle
set terminal svg size 760,380 font 'sans,10'
set output 'docs/results/figures/priors_left_turn_aggressive_refit.svg'
set title 'Left turn (A): the refit on 36 demonstrations: NLL by epoch (solid held-out, dashed train)'
set grid
set xlabel 'epoch'
set ylabel 'NLL (the networks'' own std)'
set key below horizontal reverse Left
plot 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:3 with lines lw 2 lc rgb '#1f77b4' title 'member 0', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:2 with lines dt 2 lw 1 lc rgb '#1f77b4' notitle, 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:5 with lines lw 2 lc rgb '#d62728' title 'member 1', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:4 with lines dt 2 lw 1 lc rgb '#d62728' notitle, 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:7 with lines lw 2 lc rgb '#2ca02c' title 'member 2', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:6 with lines dt 2 lw 1 lc rgb '#2ca02c' notitle, 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:9 with lines lw 2 lc rgb '#9467bd' title 'member 3', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:8 with lines dt 2 lw 1 lc rgb '#9467bd' notitle, 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:11 with lines lw 2 lc rgb '#ff7f0e' title 'member 4', 'docs/results/figures/priors_left_turn_aggressive_refit.dat' using 1:10 with lines dt 2 lw 1 lc rgb '#ff7f0e' notitle
