// Triangular fundamental-diagram fit (include/rampart/model/calibration.h).
#include "rampart/model/calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/io/process.h"
#include "rampart/model/csv_table.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/limits.h"
#include "rampart/io/enum_names.h"

namespace rampart::model {
namespace {

// Prefix sums over samples sorted by density: the sums of the free set (the first
// `k` samples) and of the congested set (the rest) in O(1).
struct PrefixSums {
  std::vector<double> r, r2, q, rq;  // size K + 1
  double qq = 0.0;
  int size = 0;

  PrefixSums(const std::vector<double>& rho, const std::vector<double>& flow) {
    size = static_cast<int>(rho.size());
    r.assign(size + 1, 0.0);
    r2 = q = rq = r;
    for (int k = 0; k < size; ++k) {
      r[k + 1] = r[k] + rho[k];
      r2[k + 1] = r2[k] + rho[k] * rho[k];
      q[k + 1] = q[k] + flow[k];
      rq[k + 1] = rq[k] + rho[k] * flow[k];
      qq += flow[k] * flow[k];
    }
  }
};

struct Candidate {
  double rho_c = 0.0, v = 0.0, w = 0.0, sse = std::numeric_limits<double>::infinity();
  bool valid = false;
};

// With rho_c fixed and the first `k` sorted samples free: the model
// q = v min(rho, rho_c) - w max(rho - rho_c, 0) is linear in (v, w); solve the 2 x 2
// normal equations [Saa Sab; Sab Sbb] [v; w] = [Saq; Sbq].
Candidate Solve(const PrefixSums& s, int k, double rho_c) {
  Candidate c;
  c.rho_c = rho_c;
  const int m = s.size - k;  // congested count
  const double cr = s.r[s.size] - s.r[k], cr2 = s.r2[s.size] - s.r2[k];
  const double cq = s.q[s.size] - s.q[k], crq = s.rq[s.size] - s.rq[k];
  const double saa = s.r2[k] + m * rho_c * rho_c;
  const double sbb = cr2 - 2.0 * rho_c * cr + m * rho_c * rho_c;
  const double sab = -rho_c * (cr - m * rho_c);
  const double saq = s.rq[k] + rho_c * cq;
  const double sbq = -(crq - rho_c * cq);
  const double det = saa * sbb - sab * sab;
  if (!(det > 1e-300 * std::max(1.0, saa * sbb))) return c;
  c.v = (sbb * saq - sab * sbq) / det;
  c.w = (saa * sbq - sab * saq) / det;
  // SSE = sum q^2 - 2 theta' b + theta' A theta = sum q^2 - theta' b at the optimum.
  c.sse = std::max(0.0, s.qq - (c.v * saq + c.w * sbq));
  c.valid = c.v > 0.0 && c.w > 0.0;
  return c;
}

}  // namespace

constexpr io::EnumName<TriangularDiagramFit::Status> kFitStatusNames[] = {
    {TriangularDiagramFit::Status::kSuccess, "success"},
    {TriangularDiagramFit::Status::kInsufficientData, "insufficient_data"},
    {TriangularDiagramFit::Status::kNoCongestedBranch, "no_congested_branch"}};

std::string ToString(TriangularDiagramFit::Status status) { return io::NameOf(status, kFitStatusNames); }

double TriangularFlow(const FundamentalDiagram& fd, double density) {
  return std::max(0.0, std::min(fd.free_flow_speed * density,
                                fd.congestion_wave_speed * (fd.jam_density - density)));
}

bool TriangularDiagramFit::Options::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (min_samples_per_branch < 1)
    return fail(
        fmt::format("min_samples_per_branch: expected >= 1, got {}", min_samples_per_branch));
  if (refinement_iterations < 0)
    return fail(fmt::format("refinement_iterations: expected >= 0, got {}", refinement_iterations));
  if (!std::isfinite(max_density)) return fail("max_density: expected a finite number");
  return true;
}

TriangularDiagramFit::Summary TriangularDiagramFit::Fit(
    const Eigen::Ref<const Eigen::VectorXd>& density, const Eigen::Ref<const Eigen::VectorXd>& flow,
    const Options& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("TriangularDiagramFit::Options: " + error);
  if (density.size() != flow.size())
    throw std::invalid_argument(fmt::format("TriangularDiagramFit: {} densities but {} flows",
                                            density.size(), flow.size()));
  Summary summary;
  std::vector<int> order;
  for (int k = 0; k < density.size(); ++k) {
    const bool keep = std::isfinite(density[k]) && std::isfinite(flow[k]) && density[k] >= 0.0 &&
                      (options.max_density <= 0.0 || density[k] <= options.max_density);
    if (keep) order.push_back(k); else ++summary.num_dropped;
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) { return density[a] < density[b]; });
  const int K = static_cast<int>(order.size());
  summary.num_samples = K;
  std::vector<double> rho(K), q(K);
  for (int k = 0; k < K; ++k) {
    rho[k] = density[order[k]];
    q[k] = flow[order[k]];
    summary.max_flow_observed = std::max(summary.max_flow_observed, q[k]);
  }
  const int m = options.min_samples_per_branch;
  if (K < 2 * m) {
    summary.status = Status::kInsufficientData;
    summary.message = fmt::format("{} usable samples, need at least {} ({} per branch)", K, 2 * m, m);
    return summary;
  }
  const PrefixSums sums(rho, q);

  // Scan: rho_c at each sample density rho[k-1] with the first k samples free
  // (a sample at rho = rho_c lies on both branches), k = m .. K - m.
  Candidate best;
  int best_k = -1;
  for (int k = m; k <= K - m; ++k) {
    if (k < K && rho[k] == rho[k - 1]) continue;  // ties stay on one side
    const Candidate c = Solve(sums, k, rho[k - 1]);
    if (c.valid && c.sse < best.sse) {
      best = c;
      best_k = k;
    }
  }
  if (best_k < 0) {
    summary.status = Status::kNoCongestedBranch;
    summary.message =
        "no breakpoint gives a positive free-flow speed and congestion wave speed: the samples "
        "do not show a congested branch (flow does not fall with density)";
    return summary;
  }
  // Refinement: between rho[k-1] and rho[k] the free set is fixed (the first k samples), so
  // S(rho_c) is smooth there; golden-section search on both neighbouring intervals.
  auto refine = [&](int k, double lo, double hi) {
    if (!(hi > lo)) return;
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double a = lo, b = hi;
    for (int it = 0; it < options.refinement_iterations; ++it) {
      const double x1 = b - g * (b - a), x2 = a + g * (b - a);
      const Candidate c1 = Solve(sums, k, x1), c2 = Solve(sums, k, x2);
      const double s1 = c1.valid ? c1.sse : std::numeric_limits<double>::infinity();
      const double s2 = c2.valid ? c2.sse : std::numeric_limits<double>::infinity();
      if (s1 <= s2) b = x2; else a = x1;
    }
    const Candidate c = Solve(sums, k, 0.5 * (a + b));
    if (c.valid && c.sse < best.sse) best = c;
  };
  if (best_k < K) refine(best_k, rho[best_k - 1], rho[best_k]);          // free set = first best_k
  if (best_k - 1 >= m) refine(best_k - 1, rho[best_k - 2], rho[best_k - 1]);  // one fewer free

  FundamentalDiagram& fd = summary.diagram;
  fd.free_flow_speed = best.v;
  fd.congestion_wave_speed = best.w;
  fd.critical_density = best.rho_c;
  fd.jam_density = best.rho_c * (best.v + best.w) / best.w;

  summary.residuals.resize(K);
  double sse = 0.0, sse_free = 0.0, sse_cong = 0.0, mean = 0.0;
  for (int k = 0; k < K; ++k) mean += q[k] / K;
  double tss = 0.0;
  for (int k = 0; k < K; ++k) {
    const double model =
        best.v * std::min(rho[k], best.rho_c) - best.w * std::max(rho[k] - best.rho_c, 0.0);
    const double r = q[k] - model;
    summary.residuals[k] = r;
    sse += r * r;
    tss += (q[k] - mean) * (q[k] - mean);
    if (rho[k] <= best.rho_c) {
      sse_free += r * r;
      ++summary.num_free;
    } else {
      sse_cong += r * r;
      ++summary.num_congested;
    }
  }
  // Residuals in the caller's sample order.
  Eigen::VectorXd ordered(K);
  std::vector<int> rank(K);
  std::iota(rank.begin(), rank.end(), 0);
  std::sort(rank.begin(), rank.end(), [&](int a, int b) { return order[a] < order[b]; });
  for (int k = 0; k < K; ++k) ordered[k] = summary.residuals[rank[k]];
  summary.residuals = ordered;
  summary.rms_residual = std::sqrt(sse / K);
  summary.rms_residual_free = summary.num_free ? std::sqrt(sse_free / summary.num_free) : 0.0;
  summary.rms_residual_congested =
      summary.num_congested ? std::sqrt(sse_cong / summary.num_congested) : 0.0;
  summary.r_squared = tss > 0.0 ? 1.0 - sse / tss : 0.0;
  summary.status = Status::kSuccess;
  summary.message = "triangular diagram fitted";
  return summary;
}

std::string TriangularDiagramFit::Summary::BriefReport() const {
  if (!is_success()) return fmt::format("fit {}: {}", ToString(status), message);
  return fmt::format(
      "triangular fit of {} samples ({} free, {} congested): v_f = {:.4f} m/s, w_c = {:.4f} m/s, "
      "rho_c = {:.5f} veh/m, rho_m = {:.5f} veh/m, capacity {:.4f} veh/s; rms residual {:.4f} veh/s, "
      "R^2 = {:.3f}",
      num_samples, num_free, num_congested, diagram.free_flow_speed, diagram.congestion_wave_speed,
      diagram.critical_density, diagram.jam_density, diagram.Capacity(), rms_residual, r_squared);
}

std::string TriangularDiagramFit::Summary::FullReport() const {
  std::string out = BriefReport() + "\n";
  if (!is_success()) return out;
  out += fmt::format("  rms residual free {:.4f} veh/s, congested {:.4f} veh/s; {} samples dropped\n",
                     rms_residual_free, rms_residual_congested, num_dropped);
  out += fmt::format("  in km and hours: v_f = {:.1f} km/h, w_c = {:.1f} km/h, rho_c = {:.1f} veh/km, "
                     "rho_m = {:.1f} veh/km, capacity {:.0f} veh/h (per lane)\n",
                     3.6 * diagram.free_flow_speed, 3.6 * diagram.congestion_wave_speed,
                     1e3 * diagram.critical_density, 1e3 * diagram.jam_density,
                     3600.0 * diagram.Capacity());
  out += fmt::format("  max observed flow {:.4f} veh/s\n", max_flow_observed);
  return out;
}

FlowDensitySamples ReadFlowDensityCsv(const std::string& path, double lanes) {
  if (!(lanes > 0.0) || !std::isfinite(lanes))
    throw InputError("--lanes", "", "a positive number of lanes", fmt::format("{}", lanes));
  const CsvTable t = ReadCsvTable(path);
  struct Choice {
    const char* name;
    double factor;
  };
  auto find = [&](std::initializer_list<Choice> choices, const char* what) {
    for (const Choice& c : choices) {
      const int col = t.Column(c.name);
      if (col >= 0) return std::make_pair(col, c.factor);
    }
    std::string names;
    for (const Choice& c : choices) names += (names.empty() ? "" : " or ") + std::string(c.name);
    throw InputError(path, "header", fmt::format("a {} column ({})", what, names), "none");
  };
  const auto [dcol, dfac] = find({{"density_veh_per_m", 1.0}, {"density_veh_per_km", 1e-3}}, "density");
  const auto [fcol, ffac] = find({{"flow_veh_per_s", 1.0}, {"flow_veh_per_h", 1.0 / 3600.0}}, "flow");
  FlowDensitySamples s;
  const int K = static_cast<int>(t.rows.size());
  s.density.resize(K);
  s.flow.resize(K);
  if (K == 0) throw InputError(path, "rows", "at least one sample row", "a header only");
  auto sample = [&](int k, int col, double factor, double limit, const char* unit) {
    const double v = t.Number(k, col) * factor / lanes;
    if (std::isfinite(v) && !(v >= 0.0 && v <= limit))
      throw InputError(path, fmt::format("line {}, column '{}'", t.line_numbers[k], t.header[col]),
                       fmt::format("a per-lane value in [0, {}] {} (the sample limit)", limit, unit), t.rows[k][col]);
    return v;
  };
  for (int k = 0; k < K; ++k) {
    s.density[k] = sample(k, dcol, dfac, kMaxSampleDensityVehPerM, "veh/m");
    s.flow[k] = sample(k, fcol, ffac, kMaxSampleFlowVehPerS, "veh/s");
  }
  return s;
}

std::string CalibrationJson(const TriangularDiagramFit::Summary& s) {
  nlohmann::ordered_json j;
  j["format"] = "rampart-calibration";
  j["format_version"] = 1;
  j["status"] = ToString(s.status);
  j["message"] = s.message;
  j["num_samples"] = s.num_samples;
  j["num_dropped"] = s.num_dropped;
  if (s.is_success()) {
    // The same field names as a scenario's "network" block, so they can be pasted in.
    j["network"] = {{"free_flow_speed_m_per_s", s.diagram.free_flow_speed},
                    {"congestion_wave_speed_m_per_s", s.diagram.congestion_wave_speed},
                    {"critical_density_veh_per_m", s.diagram.critical_density},
                    {"jam_density_veh_per_m", s.diagram.jam_density}};
    j["capacity_veh_per_s"] = s.diagram.Capacity();
    j["num_free"] = s.num_free;
    j["num_congested"] = s.num_congested;
    j["rms_residual_veh_per_s"] = s.rms_residual;
    j["rms_residual_free_veh_per_s"] = s.rms_residual_free;
    j["rms_residual_congested_veh_per_s"] = s.rms_residual_congested;
    j["r_squared"] = s.r_squared;
    j["max_flow_observed_veh_per_s"] = s.max_flow_observed;
  }
  return j.dump(2) + "\n";
}

bool WriteCalibrationFiles(const std::string& dir, const Eigen::Ref<const Eigen::VectorXd>& density,
                           const Eigen::Ref<const Eigen::VectorXd>& flow,
                           const TriangularDiagramFit::Summary& s, const std::string& title,
                           std::string* gnuplot_message) {
  namespace fs = std::filesystem;
  const fs::path d(dir);
  WriteFileAtomically(d / "fit.json", CalibrationJson(s));
  std::string samples = "# density_veh_per_m flow_veh_per_s\n";
  for (int k = 0; k < density.size(); ++k)
    if (std::isfinite(density[k]) && std::isfinite(flow[k]))
      samples += fmt::format("{:.9g} {:.9g}\n", density[k], flow[k]);
  WriteFileAtomically(d / "samples.dat", samples);
  std::string gp;
  gp += "# Scatter of flow against density with the fitted triangular diagram (rampart calibrate).\n";
  gp += "set terminal pngcairo size 900,600 noenhanced\nset output 'fit.png'\n";
  gp += fmt::format("set title \"{}\"\n", title);
  gp += "set xlabel 'density [veh/km per lane]'\nset ylabel 'flow [veh/h per lane]'\nset grid\n";
  gp += "set key outside bottom center horizontal\n";
  if (s.is_success()) {
    const FundamentalDiagram& fd = s.diagram;
    gp += fmt::format("vf = {:.9g}; wc = {:.9g}; rhoc = {:.9g}; rhom = {:.9g}\n", fd.free_flow_speed,
                      fd.congestion_wave_speed, fd.critical_density, fd.jam_density);
    gp += "q(x) = (x <= rhoc ? vf * x : wc * (rhom - x))\n";
    gp += "set xrange [0:rhom*1000*1.05]\nset yrange [0:*]\nset samples 1000\n";
    gp += fmt::format(
        "plot 'samples.dat' using ($1*1000):($2*3600) with points pt 7 ps 0.4 lc rgb '#4060a0' "
        "title 'samples ({})', \\\n  [0:rhom*1000] q(x/1000)*3600 with lines lw 2 lc rgb '#c03020' "
        "title sprintf('fit: v_f %.1f km/h, w_c %.1f km/h, rho_c %.1f, rho_m %.1f veh/km', "
        "vf*3.6, wc*3.6, rhoc*1000, rhom*1000)\n",
        s.num_samples);
  } else {
    gp += "plot 'samples.dat' using ($1*1000):($2*3600) with points pt 7 ps 0.4 title 'samples (no fit)'\n";
  }
  WriteFileAtomically(d / "fit.gp", gp);
  if (!io::FindOnPath("gnuplot")) {
    if (gnuplot_message) *gnuplot_message = "gnuplot not found: fit.png not rendered (run gnuplot fit.gp)";
    return false;
  }
  io::RunOptions run;
  run.working_directory = d;
  run.errors = io::Stream::kFile;
  run.error_file = "gnuplot.log";
  if (!io::RunProgram({"gnuplot", "fit.gp"}, run).succeeded()) {
    if (gnuplot_message) *gnuplot_message = "gnuplot failed: see gnuplot.log";
    return false;
  }
  std::error_code ec;
  fs::remove(d / "gnuplot.log", ec);
  return true;
}

}  // namespace rampart::model
