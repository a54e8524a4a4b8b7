# Paper Fig. 2: |z[k]|_2 against the certificate's bound zeta[k] over time.
# Data: fig2_bound.csv (time_s, z_norm, zeta, in_region, mu_w_sup). Edit freely;
# run with `gnuplot fig2_bound.gp` in this folder.
set datafile separator ","
set terminal pngcairo size 1200,600 font "DejaVu Sans,11"
set termoption noenhanced
set output "fig2_bound.png"
set title "Fig. 2: performance output |z[k]| and the certified bound (@TITLE@)"
set xlabel "time [s]"
set ylabel "norm [veh/m]"
set logscale y
set format y "%.0e"
set grid
set key bottom right box opaque
plot "fig2_bound.csv" every ::1 using 1:($4 > 0.5 ? $2 : 1/0) with lines lw 1.5 lc rgb "#1f77b4" title "|z[k]|, run in region", \
     "" every ::1 using 1:($4 > 0.5 ? 1/0 : $2) with lines lw 1.5 lc rgb "#ff7f0e" title "|z[k]|, after leaving the region (not covered)", \
     "" every ::1 using 1:3 with lines lw 2 dt 2 lc rgb "#d62728" title "zeta[k] = sqrt(mu1 (1-alpha)^k V(e0) + mu^2 |w|^2_inf)", \
     "" every ::1 using 1:5 with lines lw 1 dt 3 lc rgb "#7f7f7f" title "mu |w|_inf (steady part)"
