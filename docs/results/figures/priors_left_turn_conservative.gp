set terminal pngcairo size 760,720 font 'sans,10'
set output 'docs/results/figures/priors_left_turn_conservative.png'
set multiplot layout 2,1 title 'What the priors are: Left turn (C)'
set grid
set xlabel 'time into the episode (s)'
set ylabel 'prior std (mean over actions)'
set key below horizontal
set title 'own\_driver (left\_turn\_conservative, 50 test flows)'
plot 'docs/results/figures/priors_left_turn_conservative_0.dat' using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'ensemble', 0.16925723803311227 with lines dt 2 lw 1 lc rgb '#1f77b4' notitle, 'docs/results/figures/priors_left_turn_conservative_0.dat' using 1:3 with lines lw 2 lc rgb '#ff7f0e' title 'gaussian', 0.16855033119408086 with lines dt 2 lw 1 lc rgb '#ff7f0e' notitle, 'docs/results/figures/priors_left_turn_conservative_0.dat' using 1:4 with lines lw 2 lc rgb '#2ca02c' title 'fixed\_sigma', 0.20000000298023224 with lines dt 2 lw 1 lc rgb '#2ca02c' notitle
set title 'aggressive\_driver (left\_turn\_aggressive, 50 test flows)'
plot 'docs/results/figures/priors_left_turn_conservative_1.dat' using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'ensemble', 0.16925723803311227 with lines dt 2 lw 1 lc rgb '#1f77b4' notitle, 'docs/results/figures/priors_left_turn_conservative_1.dat' using 1:3 with lines lw 2 lc rgb '#ff7f0e' title 'gaussian', 0.16855033119408086 with lines dt 2 lw 1 lc rgb '#ff7f0e' notitle, 'docs/results/figures/priors_left_turn_conservative_1.dat' using 1:4 with lines lw 2 lc rgb '#2ca02c' title 'fixed\_sigma', 0.20000000298023224 with lines dt 2 lw 1 lc rgb '#2ca02c' notitle
unset multiplot
set terminal svg size 760,720 font 'sans,10'
set output 'docs/results/figures/priors_left_turn_conservative.svg'
set multiplot layout 2,1 title 'What the priors are: Left turn (C)'
set grid
set xlabel 'time into the episode (s)'
set ylabel 'prior std (mean over actions)'
set key below horizontal
set title 'own\_driver (left\_turn\_conservative, 50 test flows)'
plot 'docs/results/figures/priors_left_turn_conservative_0.dat' using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'ensemble', 0.16925723803311227 with lines dt 2 lw 1 lc rgb '#1f77b4' notitle, 'docs/results/figures/priors_left_turn_conservative_0.dat' using 1:3 with lines lw 2 lc rgb '#ff7f0e' title 'gaussian', 0.16855033119408086 with lines dt 2 lw 1 lc rgb '#ff7f0e' notitle, 'docs/results/figures/priors_left_turn_conservative_0.dat' using 1:4 with lines lw 2 lc rgb '#2ca02c' title 'fixed\_sigma', 0.20000000298023224 with lines dt 2 lw 1 lc rgb '#2ca02c' notitle
set title 'aggressive\_driver (left\_turn\_aggressive, 50 test flows)'
plot 'docs/results/figures/priors_left_turn_conservative_1.dat' using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'ensemble', 0.16925723803311227 with lines dt 2 lw 1 lc rgb '#1f77b4' notitle, 'docs/results/figures/priors_left_turn_conservative_1.dat' using 1:3 with lines lw 2 lc rgb '#ff7f0e' title 'gaussian', 0.16855033119408086 with lines dt 2 lw 1 lc rgb '#ff7f0e' notitle, 'docs/results/figures/priors_left_turn_conservative_1.dat' using 1:4 with lines lw 2 lc rgb '#2ca02c' title 'fixed\_sigma', 0.20000000298023224 with lines dt 2 lw 1 lc rgb '#2ca02c' notitle
unset multiplot
