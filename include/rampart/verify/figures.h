// Figures of the paper's numerical study as CSV data plus plain gnuplot scripts
// (templates in verify/gnuplot/*.gp, embedded at build time), rendered to PNG when
// gnuplot is installed (docs/verification.md, "Figures").
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/gain_file.h"
#include "rampart/model/actm.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/compare.h"

namespace rampart::verify {

/// |z[k]| against the certificate's bound on one simulated run (the paper's Fig. 2),
/// with the disturbance recovered from the run: w[k] = pinv([Bw; Dw]) [0; noise[k]]
/// (exactly w = [0; noise] for the default Bw = [I, 0], Dw = [0, I]).
struct BoundTrace {
  Eigen::VectorXd z_norm;        ///< size K+1
  Eigen::VectorXd zeta;          ///< size K+1
  Eigen::VectorXd mu_w_sup;      ///< mu max_(j<=k) |w[j]|, size K+1
  std::vector<char> in_region;   ///< covered: x and xhat in the region at every step so far
  int covered_steps = 0;
  int first_exit_step = -1;
  int violations = 0;            ///< covered steps with |z| > zeta
  double worst_ratio = 0.0;      ///< over covered steps
  double final_ratio = 0.0;      ///< |z[K]| / zeta[K]
  double w_sup = 0.0;            ///< max_k |w[k]|_2
};

/// `estimates` n x (K+1) from RunObserver; `nominal` gives beta, xi when the run's
/// own inputs are used for the region test (they are: inputs of step k).
BoundTrace TraceBound(const model::ActmModel& model, const model::Simulation& simulation,
                      const model::GainFile& gains, const Eigen::Ref<const Eigen::MatrixXd>& estimates);

struct FigureReport {
  bool gnuplot_found = false;
  std::string gnuplot_path;
  std::vector<std::string> data_files, scripts, pngs;  ///< file names inside the folder
  std::vector<std::string> failures;                   ///< scripts whose gnuplot run failed
  std::string message;
};

/// Writes the CSV data and scripts of Fig. 2, Fig. 3 (three PNGs), Fig. 4 and the
/// time-space heat map into `dir` (existing), then runs gnuplot on each script when
/// found on PATH. `title` goes into every figure's title.
FigureReport WriteFigures(const std::filesystem::path& dir, const model::Scenario& scenario,
                          const model::Simulation& simulation, const CompareSummary& comparison,
                          const BoundTrace& bound, const std::string& title);

/// The embedded script templates by file name (verify/gnuplot/*.gp).
const std::vector<std::pair<std::string, std::string>>& GnuplotTemplates();

/// Absolute path of an executable found on PATH, or empty.
std::string FindOnPath(const std::string& program);

}  // namespace rampart::verify
