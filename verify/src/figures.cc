// Figures: CSV data, plain gnuplot scripts, PNGs (docs/verification.md, "Figures").
#include "rampart/verify/figures.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "rampart/io/process.h"
#include "rampart/model/output.h"
#include "rampart/verify/linf_check.h"

namespace rampart::verify {

namespace internal {
const std::vector<std::pair<std::string, std::string>>& EmbeddedGnuplotTemplates();
}

const std::vector<std::pair<std::string, std::string>>& GnuplotTemplates() {
  return internal::EmbeddedGnuplotTemplates();
}

BoundTrace TraceBound(const model::ActmModel& model, const model::Simulation& sim,
                      const model::GainFile& gains, const Eigen::Ref<const Eigen::MatrixXd>& estimates) {
  const int n = model.num_states(), K = sim.NumSteps();
  const int p = static_cast<int>(sim.noise.rows());
  if (estimates.rows() != n || estimates.cols() != K + 1)
    throw std::invalid_argument("TraceBound: estimates must be n x (K+1)");
  const long q = gains.Bw.cols();
  if (gains.Dw.rows() != p || gains.Bw.rows() != n)
    throw std::invalid_argument("TraceBound: Bw / Dw do not fit the run");
  // w[k] with Bw w = 0 (no process noise in the simulation) and Dw w = noise[k].
  Eigen::MatrixXd stacked(n + p, q);
  stacked << gains.Bw, gains.Dw;
  const Eigen::MatrixXd pinv = stacked.completeOrthogonalDecomposition().pseudoInverse();
  const LinfBound bound = LinfBound::FromGains(gains);
  BoundTrace t;
  t.z_norm.resize(K + 1);
  t.zeta.resize(K + 1);
  t.mu_w_sup.resize(K + 1);
  t.in_region.assign(K + 1, 0);
  const Eigen::VectorXd e0 = sim.states.col(0) - estimates.col(0);
  const double v0 = e0.dot(gains.P * e0);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + p);
  model::StepInputs in;
  bool covered = true;
  const double mu = std::sqrt(bound.mu_squared);
  for (int k = 0; k <= K; ++k) {
    rhs.tail(p) = sim.noise.col(k);
    t.w_sup = std::max(t.w_sup, (pinv * rhs).norm());
    sim.inputs.Get(std::min(k, K - 1), &in);
    if (covered && !(model.InRegion(gains.region, sim.states.col(k), in) &&
                     model.InRegion(gains.region, estimates.col(k), in))) {
      covered = false;
      t.first_exit_step = k;
    }
    t.in_region[k] = covered ? 1 : 0;
    t.z_norm[k] = (gains.Z * (sim.states.col(k) - estimates.col(k))).norm();
    t.zeta[k] = bound.Evaluate(k, v0, t.w_sup);
    t.mu_w_sup[k] = mu * t.w_sup;
    const double ratio = t.zeta[k] > 0 ? t.z_norm[k] / t.zeta[k] : 0.0;
    if (covered) {
      ++t.covered_steps;
      t.worst_ratio = std::max(t.worst_ratio, ratio);
      if (t.z_norm[k] > (1.0 + 1e-9) * t.zeta[k]) ++t.violations;
    }
    if (k == K) t.final_ratio = ratio;
  }
  return t;
}

std::string FindOnPath(const std::string& program) {
  const std::optional<std::filesystem::path> found = io::FindOnPath(program);
  return found ? found->string() : std::string();
}

namespace {

std::string Replace(std::string text, const std::string& key, const std::string& value) {
  for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size()))
    text.replace(at, key.size(), value);
  return text;
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "nan";
  return fmt::format("{:.9g}", v);
}

/// Runs `gnuplot script` with `dir` as working directory; true on exit status 0.
bool RunGnuplot(const std::string& gnuplot, const std::filesystem::path& dir, const std::string& script) {
  io::RunOptions run;
  run.working_directory = dir;
  return io::RunProgram({gnuplot, script}, run).succeeded();
}

}  // namespace

FigureReport WriteFigures(const std::filesystem::path& dir, const model::Scenario& scenario,
                          const model::Simulation& sim, const CompareSummary& cmp,
                          const BoundTrace& bound, const std::string& title) {
  const model::Network& net = scenario.network;
  const int n = net.NumStates(), K = sim.NumSteps();
  const double T = net.time_step;
  if (cmp.observer.estimates.cols() != K + 1 || cmp.ukf.estimates.cols() != K + 1 ||
      bound.z_norm.size() != K + 1)
    throw std::invalid_argument("WriteFigures: the comparison and the bound trace must be of the same run");
  FigureReport r;
  auto write = [&](const std::string& name, const std::string& text) {
    model::WriteFileAtomically(dir / name, text);
    r.data_files.push_back(name);
  };
  // Fig. 2.
  {
    std::string s = "time_s,z_norm,zeta,in_region,mu_w_sup\n";
    for (int k = 0; k <= K; ++k)
      s += fmt::format("{},{},{},{},{}\n", Num(k * T), Num(bound.z_norm[k]), Num(bound.zeta[k]),
                       static_cast<int>(bound.in_region[k]), Num(bound.mu_w_sup[k]));
    write("fig2_bound.csv", s);
  }
  // Fig. 3: per state true, observer, UKF.
  {
    std::string s = "time_s";
    for (int j = 0; j < n; ++j) s += fmt::format(",true_{0},observer_{0},ukf_{0}", j + 1);
    s += "\n";
    for (int k = 0; k <= K; ++k) {
      s += Num(k * T);
      for (int j = 0; j < n; ++j)
        s += fmt::format(",{},{},{}", Num(sim.states(j, k)), Num(cmp.observer.estimates(j, k)),
                         Num(cmp.ukf.estimates(j, k)));
      s += "\n";
    }
    write("fig3_densities.csv", s);
  }
  // Fig. 4.
  {
    std::string s = "time_s,observer,ukf\n";
    for (int k = 0; k <= K; ++k)
      s += fmt::format("{},{},{}\n", Num(k * T), Num(cmp.observer.error_norm[k]), Num(cmp.ukf.error_norm[k]));
    write("fig4_error_norm.csv", s);
  }
  // Time-space: one block per time (every `stride` steps), one row per section.
  {
    const int stride = std::max(1, K / 600);
    std::string s = "# time_s,section,true,observer,ukf (blocks of one time each)\n";
    for (int k = 0; k <= K; k += stride) {
      for (int i = 0; i < net.num_sections; ++i)
        s += fmt::format("{},{},{},{},{}\n", Num(k * T), i + 1, Num(sim.states(i, k)),
                         Num(std::clamp(cmp.observer.estimates(i, k), 0.0, net.JamDensity(i))),
                         Num(cmp.ukf.estimates(i, k)));
      s += "\n";
    }
    write("timespace.csv", s);
  }
  // Scripts.
  double rho_max = 0.0;
  for (int j = 0; j < n; ++j) rho_max = std::max(rho_max, sim.states.row(j).maxCoeff());
  rho_max = std::min(net.JamDensities().maxCoeff(), 1.15 * rho_max);
  const std::string ukf_settings =
      fmt::format("alpha = {}, beta = {}, kappa = {}, Q = {} I", cmp.ukf_options.alpha, cmp.ukf_options.beta,
                  cmp.ukf_options.kappa, cmp.ukf_options.process_noise_variance);
  for (const auto& [name, text] : GnuplotTemplates()) {
    std::string script = text;
    script = Replace(script, "@TITLE@", title);
    script = Replace(script, "@NUM_SECTIONS@", std::to_string(net.num_sections));
    script = Replace(script, "@NUM_ON@", std::to_string(net.NumOnRamps()));
    script = Replace(script, "@NUM_OFF@", std::to_string(net.NumOffRamps()));
    script = Replace(script, "@RHO_MAX@", Num(rho_max));
    script = Replace(script, "@UKF_SETTINGS@", ukf_settings);
    model::WriteFileAtomically(dir / name, script);
    r.scripts.push_back(name);
  }
  r.gnuplot_path = FindOnPath("gnuplot");
  r.gnuplot_found = !r.gnuplot_path.empty();
  if (!r.gnuplot_found) {
    r.message = "gnuplot not found on PATH: wrote the data and the scripts, no PNG (install gnuplot-nox, "
                "then run `gnuplot <script>.gp` in " + dir.string() + ")";
    return r;
  }
  for (const std::string& script : r.scripts) {
    if (!RunGnuplot(r.gnuplot_path, dir, script)) r.failures.push_back(script);
  }
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().extension() == ".png") r.pngs.push_back(entry.path().filename().string());
  std::sort(r.pngs.begin(), r.pngs.end());
  r.message = r.failures.empty()
                  ? fmt::format("gnuplot rendered {} PNG files", r.pngs.size())
                  : fmt::format("gnuplot failed on {} of {} scripts", r.failures.size(), r.scripts.size());
  return r;
}

}  // namespace rampart::verify
