# The componentwise bound max_i b_i over time beside the actual error, one run of the case
# study under its estimation protocol (docs/case-study.md, "The componentwise bound,
# measured"). Made by examples/paper_case_study/componentwise_figure.sh; inputs: the trace
# CSVs of `rampart verify --protocol --componentwise --observer plain --trace-run 1
# --trace-csv` for the 13-sensor (paper) and the 30-sensor (all) local gains, the claim level
# (level, veh/km) and the PNG to write (out).
set terminal pngcairo size 1200,750 font ",11"
set output out
set datafile separator ","
set key outside bottom center horizontal maxrows 3 box
set xlabel "time [s]" offset 0,0.8
set ylabel "veh/km per cell"
set y2label "sections above critical density"
set logscale y
set yrange [0.5:300]
set y2range [0:10]
set ytics nomirror
set y2tics 0, 1, 10
set grid xtics ytics
set title sprintf("Case study, one run of its estimation protocol: componentwise bound max_i b_i vs actual max |e_i| (claim level %g veh/km)", level)
plot paper using 1:6 axes x1y2 with filledcurves x1 fillcolor rgb "#dddddd" title "sections above critical (right axis)", \
     paper using 1:4 with lines lw 1 dt 3 lc rgb "black" title "physical box max_i a_i (no information)", \
     paper using 1:9 with lines lw 2 lc rgb "#1f77b4" title "bound, 13 sensors (local gain)", \
     all using 1:9 with lines lw 2 lc rgb "#d62728" title "bound, all 30 sensors (local gain)", \
     paper using 1:3 with lines lw 1.5 lc rgb "#2ca02c" title "actual max_i |e_i|, 13 sensors", \
     all using 1:3 with lines lw 1 lc rgb "#ff7f0e" title "actual max_i |e_i|, 30 sensors", \
     level with lines lw 1 dt 2 lc rgb "#555555" title "claim level"
