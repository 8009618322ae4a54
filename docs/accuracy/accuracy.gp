# gnuplot script written by swirl study accuracy; run from this folder: gnuplot accuracy.gp
if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo noenhanced size 1000,700 font ',10' } else { set terminal png size 1000,700 }
set datafile separator ','
set grid
set key below
set format x '%g'
set format y '%g'
set autoscale fix
set offsets graph 0.08, graph 0.08, graph 0.08, graph 0.08
set xlabel 'wall seconds per simulated second (2D, this machine)'

set output 'dam_break_front_error.png.tmp'
set title "2D dam break: surge front vs Koshizuka & Oka 1996"
set ylabel "RMS error of x_front / L"
unset logscale x
unset logscale y
plot 'plots/dam_break_front_error.csv' index 0 using 1:2 with linespoints lt 1 lw 2 pt 7 title "density tolerance η (%)", '' index 0 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 1 notitle, \
     'plots/dam_break_front_error.csv' index 1 using 1:2 with linespoints lt 2 lw 2 pt 7 title "divergence tolerance η_v (%)", '' index 1 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 2 notitle, \
     'plots/dam_break_front_error.csv' index 2 using 1:2 with linespoints lt 3 lw 2 pt 7 title "particle radius r (m)", '' index 2 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 3 notitle, \
     'plots/dam_break_front_error.csv' index 3 using 1:2 with linespoints lt 4 lw 2 pt 7 title "CFL factor λ", '' index 3 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 4 notitle, \
     'plots/dam_break_front_error.csv' index 4 using 1:2 with linespoints lt 5 lw 2 pt 7 title "micropolar model (ν_t = 0.05 m²/s, the demos' value)", '' index 4 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 5 notitle, \
     'plots/dam_break_front_error.csv' index 5 using 1:2 with linespoints lt 6 lw 2 pt 7 title "XSPH ε", '' index 5 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 6 notitle
unset output

set output 'dam_break_density_error.png.tmp'
set title "2D dam break: mean density error"
set ylabel "achieved mean density error per step, % (average over steps)"
unset logscale x
set logscale y
plot 'plots/dam_break_density_error.csv' index 0 using 1:2 with linespoints lt 1 lw 2 pt 7 title "density tolerance η (%)", '' index 0 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 1 notitle, \
     'plots/dam_break_density_error.csv' index 1 using 1:2 with linespoints lt 2 lw 2 pt 7 title "divergence tolerance η_v (%)", '' index 1 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 2 notitle, \
     'plots/dam_break_density_error.csv' index 2 using 1:2 with linespoints lt 3 lw 2 pt 7 title "particle radius r (m)", '' index 2 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 3 notitle, \
     'plots/dam_break_density_error.csv' index 3 using 1:2 with linespoints lt 4 lw 2 pt 7 title "CFL factor λ", '' index 3 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 4 notitle, \
     'plots/dam_break_density_error.csv' index 4 using 1:2 with linespoints lt 5 lw 2 pt 7 title "micropolar model (ν_t = 0.05 m²/s, the demos' value)", '' index 4 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 5 notitle, \
     'plots/dam_break_density_error.csv' index 5 using 1:2 with linespoints lt 6 lw 2 pt 7 title "XSPH ε", '' index 5 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 6 notitle
unset output

set output 'column_pressure_error.png.tmp'
set title "2D column: layer pressure vs rho g d"
set ylabel "mean |p - rho g d| / (rho g d) over layers"
unset logscale x
set logscale y
plot 'plots/column_pressure_error.csv' index 0 using 1:2 with linespoints lt 1 lw 2 pt 7 title "density tolerance η (%)", '' index 0 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 1 notitle, \
     'plots/column_pressure_error.csv' index 1 using 1:2 with linespoints lt 2 lw 2 pt 7 title "divergence tolerance η_v (%)", '' index 1 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 2 notitle, \
     'plots/column_pressure_error.csv' index 2 using 1:2 with linespoints lt 3 lw 2 pt 7 title "particle radius r (m)", '' index 2 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 3 notitle
unset output

set output 'column_density_error.png.tmp'
set title "2D column: mean density error"
set ylabel "achieved mean density error per step, %"
unset logscale x
set logscale y
plot 'plots/column_density_error.csv' index 0 using 1:2 with linespoints lt 1 lw 2 pt 7 title "density tolerance η (%)", '' index 0 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 1 notitle, \
     'plots/column_density_error.csv' index 1 using 1:2 with linespoints lt 2 lw 2 pt 7 title "divergence tolerance η_v (%)", '' index 1 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 2 notitle, \
     'plots/column_density_error.csv' index 2 using 1:2 with linespoints lt 3 lw 2 pt 7 title "particle radius r (m)", '' index 2 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 3 notitle
unset output

set output 'cavity_re100_error.png.tmp'
set title "cavity Re = 100: u(x = 0.5) vs Ghia et al. 1982"
set ylabel "L2 error of u / U_lid"
set logscale x
unset logscale y
plot 'plots/cavity_re100_error.csv' index 0 using 1:2 with linespoints lt 1 lw 2 pt 7 title "particle radius r (m)", '' index 0 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 1 notitle, \
     'plots/cavity_re100_error.csv' index 1 using 1:2 with linespoints lt 2 lw 2 pt 7 title "XSPH ε", '' index 1 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 2 notitle
unset output

set output 'cavity_re1000_error.png.tmp'
set title "cavity Re = 1000 (not steady): u(x = 0.5) vs Ghia et al. 1982"
set ylabel "L2 error of u / U_lid"
unset logscale x
unset logscale y
plot 'plots/cavity_re1000_error.csv' index 0 using 1:2 with linespoints lt 1 lw 2 pt 7 title "particle radius r (m)", '' index 0 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 1 notitle, \
     'plots/cavity_re1000_error.csv' index 1 using 1:2 with linespoints lt 2 lw 2 pt 7 title "micropolar model (ν_t = 0.05 m²/s, the demos' value)", '' index 1 using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt 2 notitle
unset output
