# Time-space diagram (heat map) of section densities: true, observer estimate, UKF
# estimate. The congestion wave shows as a dark band travelling upstream (towards
# section 1) as time goes on. Data: timespace.csv (time_s, section, true, observer,
# ukf; one block per time). Edit freely; run `gnuplot timespace.gp`.
set datafile separator ","
set terminal pngcairo size 1400,1000 font "DejaVu Sans,10"
set termoption noenhanced
set output "timespace.png"
N = @NUM_SECTIONS@
set palette defined (0 "#ffffcc", 0.2 "#a1dab4", 0.4 "#41b6c4", 0.6 "#2c7fb8", 0.8 "#253494", 1 "#081d58")
set cbrange [0:@RHO_MAX@]
set cblabel "density [veh/m]"
set yrange [0.5:N + 0.5]
set ytics 1
set autoscale xfix
set xlabel "time [s]"
set ylabel "section (traffic flows upward)"
set multiplot layout 3,1 title "Time-space diagram of section densities (@TITLE@)"
set title "true x[k]"
plot "timespace.csv" using 1:2:3 with image notitle
set title "L-infinity observer xhat[k]"
plot "timespace.csv" using 1:2:4 with image notitle
set title "UKF xhat[k] (@UKF_SETTINGS@)"
plot "timespace.csv" using 1:2:5 with image notitle
unset multiplot
