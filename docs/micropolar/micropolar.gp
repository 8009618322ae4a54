# Plots of docs/micropolar.md; run from this folder (scripts/micropolar_tank.sh does): gnuplot micropolar.gp
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo noenhanced size 1000,600 font ',10' } else { set terminal png size 1000,600 }
set datafile separator ','
set grid
set key outside right
set xlabel 'time (s)'

set output 'kinetic_energy.png'
set title 'Closed tank, r = 5 mm: kinetic energy (swirl; the authors library dashed)'
set ylabel 'kinetic energy (J/m)'
set logscale y
set yrange [0.1:300]
plot 'csph.csv' using 2:3 with lines lw 2 title 'CSPH', \
     'vcsph.csv' using 2:3 with lines lw 2 title 'VCSPH eps 0.1', \
     'paper_nut0.2.csv' using 2:3 with lines lw 2 title 'paper nu_t 0.2', \
     'bounded_nut0.2.csv' using 2:3 with lines lw 2 title 'bounded nu_t 0.2 (beta 0.5)', \
     'bounded_beta1_nut0.2.csv' using 2:3 with lines lw 2 title 'bounded nu_t 0.2, beta 1', \
     'bounded_beta1_nut0.3.csv' using 2:3 with lines lw 2 title 'bounded nu_t 0.3, beta 1', \
     'peer_2d_micropolar_nut0_zeta0.1.csv' using 1:2 with lines dt 2 lw 2 title 'authors: classical', \
     'peer_2d_micropolar_nut0.2_zeta0.1.csv' using 1:2 with lines dt 2 lw 2 title 'authors: nu_t 0.2'
unset output

set output 'total_energy.png'
set title 'Closed tank: total energy E = kinetic + potential + rotational (authors: kinetic + potential)'
set ylabel 'energy (J/m)'
unset logscale y
set yrange [0:1200]
plot 'csph.csv' using 2:6 with lines lw 2 title 'CSPH', \
     'paper_nut0.1.csv' using 2:6 with lines lw 2 title 'paper nu_t 0.1', \
     'paper_nut0.2.csv' using 2:6 with lines lw 2 title 'paper nu_t 0.2', \
     'paper_nut0.3.csv' using 2:6 with lines lw 2 title 'paper nu_t 0.3 (blows up)', \
     'bounded_nut0.3.csv' using 2:6 with lines lw 2 title 'bounded nu_t 0.3', \
     'bounded_beta1_nut0.3.csv' using 2:6 with lines lw 2 title 'bounded nu_t 0.3, beta 1', \
     'peer_2d_micropolar_nut0.2_zeta0.1.csv' using 1:4 with lines dt 2 lw 2 title 'authors: nu_t 0.2', \
     'peer_2d_micropolar_nut0.3_zeta0.1.csv' using 1:4 with lines dt 2 lw 2 title 'authors: nu_t 0.3'
unset output

set output 'enstrophy.png'
set title 'Closed tank: enstrophy sum m |curl v|^2'
set ylabel 'enstrophy (kg/s^2 per m)'
set logscale y
set yrange [*:*]
plot 'csph.csv' using 2:7 with lines lw 2 title 'CSPH', \
     'vcsph.csv' using 2:7 with lines lw 2 title 'VCSPH eps 0.1', \
     'paper_nut0.2.csv' using 2:7 with lines lw 2 title 'paper nu_t 0.2', \
     'bounded_nut0.2.csv' using 2:7 with lines lw 2 title 'bounded nu_t 0.2 (beta 0.5)', \
     'bounded_beta1_nut0.2.csv' using 2:7 with lines lw 2 title 'bounded nu_t 0.2, beta 1'
unset output

set output 'long_kinetic_energy.png'
set title 'Closed tank for a minute: kinetic energy'
set ylabel 'kinetic energy (J/m)'
set logscale y
set yrange [0.01:300]
plot 'long_csph.csv' using 2:3 with lines lw 2 title 'CSPH', \
     'long_bounded_nut0.1.csv' using 2:3 with lines lw 2 title 'bounded nu_t 0.1', \
     'long_bounded_nut0.3.csv' using 2:3 with lines lw 2 title 'bounded nu_t 0.3', \
     'long_bounded_beta1_nut0.1.csv' using 2:3 with lines lw 2 title 'bounded nu_t 0.1, beta 1', \
     'long_bounded_beta1_nut0.3.csv' using 2:3 with lines lw 2 title 'bounded nu_t 0.3, beta 1'
unset output
