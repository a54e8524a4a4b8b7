# Time-space diagrams of SUMO's ground truth and the two estimates, side by side.
# gnuplot -e "truth='T.csv'; obs='O.csv'; ukf='U.csv'; out='tsd.png'; N=20 [; ukflabel='...']" time_space.gp
# Files in the states.csv format (step, time_s, rho_1..rho_N, ...); densities are shown
# per lane in veh/km (sections 1-14 have three lanes, 15-20 two).
if (!exists('ukflabel')) ukflabel = 'UKF (paper settings)'
lanes(i) = (i <= 14 ? 3.0 : 2.0)
set datafile separator ','
set terminal pngcairo size 1500,520 noenhanced font ',10'
set output out
set multiplot layout 1,3 title 'sumo_corridor: density per lane [veh/km] over time (x) and section (y)'
set palette defined (0 '#ffffff', 15 '#9ecae1', 30 '#fdd49e', 60 '#e34a33', 130 '#67000d')
set cbrange [0:130]
set xrange [0:3600]
set yrange [0.5:N+0.5]
set xlabel 'time [s]'
set ylabel 'section'
set ytics 2
unset key
do for [f in truth.' '.obs.' '.ukf] {
  name = (f eq truth) ? 'SUMO truth (edgeData)' : ((f eq obs) ? 'observer (certified gain)' : ukflabel)
  set title name
  plot for [i=1:N] f every 5::1 using 2:(i):(column(i+2)*1000/lanes(i)) with points pt 5 ps 0.45 lc palette
}
unset multiplot
