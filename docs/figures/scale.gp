# Time and peak memory of the corridor observer design against the number of sections N
# (docs/benchmarks.md, "Scale: time and memory against N"), one line per method, log-log.
# The data are benchmarks/scale_bench's --csv rows, kept in docs/figures/scale.csv (N, n,
# method, status, variables, order, largest_clique, seconds, peak_mib, iterations, mu),
# grouped by method so that each method's points are consecutive (one line each).
# Regenerate with: gnuplot docs/figures/scale.gp (from the repository's top folder; writes
# docs/figures/scale.png). Rows whose status is not Certified / solved / pdFEAS / pFEAS
# (a time limit, a failure) are left out.
set terminal pngcairo size 1200,520 font "Sans,11" noenhanced
set output "docs/figures/scale.png"
set datafile separator ","
set multiplot layout 1,2
set logscale xy
set grid
set key top left
set xlabel "sections N (ramps at every third; states n = N + 2 floor(N/3))"
ok(s) = (s eq "Certified" || s eq "solved" || s eq "pdFEAS" || s eq "pFEAS")
pick(m, col) = (strcol(3) eq m && ok(strcol(4))) ? column(col) : 1/0
name(i) = i == 1 ? "dense ours" : i == 2 ? "structured ours" : i == 3 ? "structured dense" : i == 4 ? "csdp" : "sdpa"
set title "wall seconds per design (one process)"
set ylabel "s"
plot for [i=1:5] "docs/figures/scale.csv" using 1:(pick(name(i), 8)) with linespoints lw 2 pt 7 title name(i)
set title "peak resident memory"
set ylabel "MiB"
plot for [i=1:5] "docs/figures/scale.csv" using 1:(pick(name(i), 9)) with linespoints lw 2 pt 7 title name(i)
unset multiplot
