# Paper Fig. 3: true x[k] and estimated xhat[k] densities on (a) sections,
# (b) on-ramps, (c) off-ramps: one PNG each, one panel per cell.
# Data: fig3_densities.csv (time_s, then per state j: true_j, observer_j, ukf_j, in the
# state order sections, on-ramps, off-ramps). Edit freely; run `gnuplot fig3_densities.gp`.
set datafile separator ","
N = @NUM_SECTIONS@
NI = @NUM_ON@
NO = @NUM_OFF@
RHO_MAX = @RHO_MAX@
set terminal pngcairo size 1600,700 font "DejaVu Sans,9"
set termoption noenhanced
set grid
set yrange [0:RHO_MAX]
set key top left font ",8"
col_true(j) = 2 + 3*(j-1)
col_obs(j) = 3 + 3*(j-1)
col_ukf(j) = 4 + 3*(j-1)
do for [part=1:3] {
  first = (part == 1) ? 1 : ((part == 2) ? N + 1 : N + NI + 1)
  count = (part == 1) ? N : ((part == 2) ? NI : NO)
  name = (part == 1) ? "section" : ((part == 2) ? "on-ramp" : "off-ramp")
  if (count > 0) {
    set output sprintf("fig3_%s.png", (part == 1) ? "sections" : ((part == 2) ? "on_ramps" : "off_ramps"))
    cols = (count < 5) ? count : 5
    rows = int((count + cols - 1) / cols)
    set multiplot layout rows, cols title sprintf("Fig. 3(%s): true and estimated densities on %ss [veh/m] (@TITLE@)", (part == 1) ? "a" : ((part == 2) ? "b" : "c"), name)
    do for [i=1:count] {
      j = first + i - 1
      set title sprintf("%s %d", name, i) offset 0,-0.6
      plot "fig3_densities.csv" every ::1 using 1:col_true(j) with lines lw 1.6 lc rgb "black" title (i == 1 ? "true" : ""), \
           "" every ::1 using 1:col_obs(j) with lines lw 1 lc rgb "#1f77b4" title (i == 1 ? "observer" : ""), \
           "" every ::1 using 1:col_ukf(j) with lines lw 0.5 lc rgb "#e377c2" title (i == 1 ? "UKF" : "")
    }
    unset multiplot
  }
}
