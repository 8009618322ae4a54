# The propeller's plots in docs/micropolar.md (Fig. 5); run from this folder, as scripts/propeller_fig5.sh does:
#   gnuplot -e "tag='r7.5mm'" propeller.gp
if (!exists('tag')) tag = 'r7.5mm'
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo noenhanced size 1200,900 font ',10' } else { set terminal png size 1200,900 }
set datafile separator ','
set key autotitle columnhead  # the first line of energy.csv names the columns
set grid
set key top left
set xlabel 'time (s)'
f(m) = sprintf('propeller_%s_%s.csv', tag, m)
do for [m in 'csph bounded_nut0.2 bounded_nut0.3'] {
    stats f(m) using 6 every ::0::0 nooutput
    eval(sprintf('e0_%s = STATS_min', m eq 'csph' ? 'csph' : (m eq 'bounded_nut0.2' ? 'b2' : 'b3')))
}
set output sprintf('propeller_%s.png', tag)
set multiplot layout 2,2 title sprintf('Propeller at 150 RPM (paper Fig. 5), %s: CSPH and the bounded micropolar mode', tag)
set title 'far third (x > 1.6 m): kinetic energy'
set ylabel 'J'
plot f('csph') using 2:11 with lines lw 2 title 'CSPH', \
     f('bounded_nut0.2') using 2:11 with lines lw 2 title 'bounded nu_t 0.2', \
     f('bounded_nut0.3') using 2:11 with lines lw 2 title 'bounded nu_t 0.3'
set title 'far third: mean |curl v|'
set ylabel '1/s'
plot f('csph') using 2:12 with lines lw 2 title 'CSPH', \
     f('bounded_nut0.2') using 2:12 with lines lw 2 title 'bounded nu_t 0.2', \
     f('bounded_nut0.3') using 2:12 with lines lw 2 title 'bounded nu_t 0.3'
set title 'basin: kinetic energy (particles inside the basin)'
set ylabel 'J'
plot f('csph') using 2:($3-$14) with lines lw 2 title 'CSPH', \
     f('bounded_nut0.2') using 2:($3-$14) with lines lw 2 title 'bounded nu_t 0.2', \
     f('bounded_nut0.3') using 2:($3-$14) with lines lw 2 title 'bounded nu_t 0.3'
set title 'energy gained E - E(0) against the motor work on the fluid (dashed)'
set ylabel 'J'
plot f('csph') using 2:($6-e0_csph) with lines lw 2 lc 1 title 'CSPH', \
     f('csph') using 2:8 with lines dt 2 lw 2 lc 1 notitle, \
     f('bounded_nut0.2') using 2:($6-e0_b2) with lines lw 2 lc 2 title 'bounded nu_t 0.2', \
     f('bounded_nut0.2') using 2:8 with lines dt 2 lw 2 lc 2 notitle, \
     f('bounded_nut0.3') using 2:($6-e0_b3) with lines lw 2 lc 3 title 'bounded nu_t 0.3', \
     f('bounded_nut0.3') using 2:8 with lines dt 2 lw 2 lc 3 notitle
unset multiplot
unset output
