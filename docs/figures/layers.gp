# The module layers of rampart (docs/architecture.md): one box per CMake library, an arrow
# from a module to each module it links. Regenerate with: gnuplot docs/figures/layers.gp
# (run from the repository's top folder; writes docs/figures/layers.png).
set terminal pngcairo size 1100,720 font "Sans,11" noenhanced
set output "docs/figures/layers.png"
unset border; unset tics; unset key
set xrange [0:10.2]; set yrange [0:8.2]
set margins 0,0,0,0

# each box: 2 w x 2 h, centred on (X, Y), the library name over what it owns
w = 1.45; h = 0.42
array X[9]; array Y[9]; array N[9]; array D[9]
N[1] = "rampart::io";      X[1] = 5.0; Y[1] = 0.6; D[1] = "io/: errors, files, JSON, CSV, programs"
N[2] = "rampart::model";   X[2] = 3.0; Y[2] = 2.1; D[2] = "model/: ACTM, scenarios, gain-file format"
N[3] = "rampart::sdp";     X[3] = 7.9; Y[3] = 2.1; D[3] = "design/sdp/: interior-point SDP solver"
N[4] = "rampart::sumo";    X[4] = 1.6; Y[4] = 5.3; D[4] = "sumo/: SUMO export, run, import"
N[5] = "rampart::design";  X[5] = 6.9; Y[5] = 3.8; D[5] = "design/src/: LMIs, recheck, gain writers"
N[6] = "rampart::verify";  X[6] = 5.0; Y[6] = 5.3; D[6] = "verify/: runs, Lipschitz, baselines"
N[7] = "rampart::sweep";   X[7] = 8.5; Y[7] = 5.3; D[7] = "sweep/: specs, items, results, engines"
N[8] = "rampart (program)"; X[8] = 4.2; Y[8] = 7.2; D[8] = "cli/: one file per subcommand"
N[9] = "librampart_mpi.so"; X[9] = 8.5; Y[9] = 7.2; D[9] = "sweep/mpi/: the MPI engine"

do for [i=1:9] {
  set object i rect center X[i],Y[i] size 2*w,2*h fc rgb (i == 9 ? "#f4e8d0" : "#dde8f4") fs solid 1.0 border rgb "#335577" lw 1.5
  set label 2*i-1 N[i] at X[i],Y[i]+0.14 center front font "Sans Bold,11"
  set label 2*i D[i] at X[i],Y[i]-0.17 center front font "Sans,9" tc rgb "#444444"
}

# the links: an arrow from the edge of box FROM to the edge of box TO
array FROM[20]; array TO[20]; array DASH[20]
n = 0
n = n + 1; FROM[n] = 2; TO[n] = 1; DASH[n] = 0
n = n + 1; FROM[n] = 3; TO[n] = 1; DASH[n] = 0
n = n + 1; FROM[n] = 4; TO[n] = 2; DASH[n] = 0
n = n + 1; FROM[n] = 5; TO[n] = 2; DASH[n] = 0
n = n + 1; FROM[n] = 5; TO[n] = 3; DASH[n] = 0
n = n + 1; FROM[n] = 6; TO[n] = 2; DASH[n] = 0
n = n + 1; FROM[n] = 7; TO[n] = 5; DASH[n] = 0
n = n + 1; FROM[n] = 7; TO[n] = 6; DASH[n] = 0
n = n + 1; FROM[n] = 8; TO[n] = 7; DASH[n] = 0
n = n + 1; FROM[n] = 8; TO[n] = 4; DASH[n] = 0
n = n + 1; FROM[n] = 8; TO[n] = 6; DASH[n] = 0
n = n + 1; FROM[n] = 7; TO[n] = 9; DASH[n] = 1
do for [e=1:n] {
  a = FROM[e]; b = TO[e]
  dx = X[b] - X[a]; dy = Y[b] - Y[a]
  # leave box a and enter box b through the sides the segment crosses
  ta = (abs(dx) * h > abs(dy) * w) ? w / abs(dx) : h / abs(dy)
  x0 = X[a] + ta*dx; y0 = Y[a] + ta*dy; x1 = X[b] - ta*dx; y1 = Y[b] - ta*dy
  if (DASH[e]) {
    set arrow 100+e from x0,y0 to x1,y1 head filled size 0.12,20 lw 1.4 lc rgb "#aa7722" dt 2 back
  } else {
    set arrow 100+e from x0,y0 to x1,y1 head filled size 0.12,20 lw 1.4 lc rgb "#335577" back
  }
}
set label 100 "an arrow: links (may include the public headers of); dashed: opened with dlopen under mpirun/srun" \
    at 0.2,8.0 left font "Sans,9" tc rgb "#444444"
plot NaN
