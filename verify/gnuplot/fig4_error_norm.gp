# Paper Fig. 4: estimation error norm |e[k]|_2 of the L-infinity observer and the UKF.
# Data: fig4_error_norm.csv (time_s, observer, ukf). Edit freely; run `gnuplot fig4_error_norm.gp`.
set datafile separator ","
set terminal pngcairo size 1200,600 font "DejaVu Sans,11"
set termoption noenhanced
set output "fig4_error_norm.png"
set title "Fig. 4: estimation error norm |x[k] - xhat[k]|_2 (@TITLE@)"
set xlabel "time [s]"
set ylabel "|e[k]|_2 [veh/m]"
set logscale y
set format y "%.0e"
set grid
set key bottom right box opaque
plot "fig4_error_norm.csv" every ::1 using 1:2 with lines lw 1.5 lc rgb "#1f77b4" title "L-infinity observer", \
     "" every ::1 using 1:3 with lines lw 1.5 lc rgb "#d62728" title "UKF (@UKF_SETTINGS@)"
