// Observer design: one certified solve of Theorem 1, its status and reports
// (include/rampart/design/design.h, docs/lmi-derivations.md).
#include "rampart/design/design.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "design_detail.h"
#include "rampart/design/problem_data.h"
#include "rampart/model/input_error.h"
#include "rampart/io/enum_names.h"

namespace rampart::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;

using detail::kInf;

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

constexpr io::EnumName<DesignStatus> kDesignStatusNames[] = {
    {DesignStatus::kNotRun, "NotRun"}, {DesignStatus::kCertified, "Certified"},
    {DesignStatus::kInfeasible, "Infeasible"}, {DesignStatus::kRecheckFailed, "RecheckFailed"},
    {DesignStatus::kSolverFailed, "SolverFailed"}};

std::string ToString(DesignStatus s) { return io::NameOf(s, kDesignStatusNames, "Unknown"); }

bool DesignOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  if (!(alpha > 0.0 && alpha < 1.0)) return fail(fmt::format("alpha must be in (0, 1), got {}", alpha));
  if (!(mu1 > 0.0) || !std::isfinite(mu1)) return fail(fmt::format("mu1 must be positive, got {}", mu1));
  if (!(margin_factor >= 1e-9 && margin_factor < 1e-1)) return fail("margin_factor must be in [1e-9, 0.1)");
  if (!(solve_margin_factor >= margin_factor)) return fail("solve_margin_factor must be >= margin_factor");
  return backend.IsValid(error);
}

std::string DesignSummary::BriefReport() const {
  std::string s = fmt::format("{}: {}", ToString(status), message);
  if (status == DesignStatus::kCertified) s += fmt::format(" (mu = {:.6g})", mu);
  return s;
}

std::string DesignSummary::FullReport() const {
  std::string s = BriefReport() + "\n";
  s += fmt::format("  LMI 1 order {}, {} scalar variables, {:.3f} s\n", lmi_size, num_variables, seconds);
  s += "  solver: " + solver.message + fmt::format(" ({} iterations, {:.3f} s)\n", solver.iterations, solver.total_seconds);
  if (status == DesignStatus::kInfeasible) s += "  infeasibility ray: " + ray.Report() + "\n";
  if (!certificate.blocks.empty()) {
    s += fmt::format("  certificate (lambda_max <= -{:.3e} = -{:g} lambda_min(P), lambda_min(P) = {:.3e}): {}\n",
                     certificate.required_margin, certificate.margin_factor, certificate.p_min_eigenvalue,
                     certificate.holds ? "holds" : "FAILS");
    for (const Certificate::Block& b : certificate.blocks)
      s += fmt::format("    {}: lambda_max = {:.6e}\n", b.name, b.max_eigenvalue);
  }
  return s;
}

std::string NoConclusionReason(const sdp::SolverSummary& s) {
  return fmt::format("{} at iteration {}, pinf {:.1e}, dinf {:.1e}, gap {:.1e} ({})", sdp::ToString(s.status), s.iterations,
                     s.primal_infeasibility, s.dual_infeasibility, s.relative_gap, s.message);
}

std::string SolverSummaryJson(const sdp::SolverSummary& s, const std::string& backend) {
  json j = s.ToJson();
  j["backend"] = backend;
  return j.dump();
}

namespace {

/// Fills the gain file's numbers from solved variables (user scaling) and rechecks.
/// `L_given` (dilated structured formulation): L = G^-1 W, computed by the caller with the
/// pattern of W; otherwise L = P^-1 Y.
void FillGains(const ObserverProblem& d, Formulation f, double alpha, const MatrixXd& P_in,
               const MatrixXd& Y_in, double eps, const VectorXd& tau, double mu0, double mu1, double mu2,
               double margin_factor, GainFile* g, const MatrixXd* L_given = nullptr) {
  const MatrixXd P = 0.5 * (P_in + P_in.transpose());
  g->formulation = ToString(f);
  g->P = P;
  g->L = L_given ? *L_given : MatrixXd(P.ldlt().solve(Y_in));
  g->Y = P * g->L;
  StoreProblemData(d, f == Formulation::kMultiplier, g);
  g->alpha = alpha;
  g->mu0 = mu0;
  g->mu1 = mu1;
  g->mu2 = mu2;
  g->mu = std::sqrt(mu0 * mu1 + mu2);
  g->mu0_normalised = mu0 * mu1;
  g->gamma = f == Formulation::kMultiplier ? 0.0 : d.gamma;
  g->epsilon = f == Formulation::kMultiplier ? 0.0 : std::max(0.0, eps);
  g->multipliers = f == Formulation::kMultiplier ? VectorXd(tau.cwiseMax(0.0)) : VectorXd();
  g->certificate.margin_factor = margin_factor;
  g->certificate = RecheckCertificate(*g);
}

/// The gain file's numbers from a solution x of the normalised program t, rescaled by
/// `scale` (P = scale P', Y = scale Y', eps, tau likewise, mu0 = scale mu0', mu1 = 1/scale:
/// docs/paper-notes.md section 2, "Scale"), and rechecked at that scale.
GainFile GainsFromNormalised(const ObserverProblem& d, const TheoremOneProgram& t, const CompiledLmiProgram& compiled,
                             const VectorXd& x, double alpha, double margin_factor, double scale) {
  const double eps = t.formulation == Formulation::kMultiplier ? 0.0 : compiled.Value(t.eps, x)(0, 0) * scale;
  VectorXd tau(t.tau.size());
  for (size_t k = 0; k < t.tau.size(); ++k) tau(k) = compiled.Value(t.tau[k], x)(0, 0) * scale;
  const double mu0 = std::max(0.0, compiled.Value(t.mu0_var, x)(0, 0)) * scale;
  const double mu2 = std::max(0.0, compiled.Value(t.mu2, x)(0, 0));  // not rescaled
  GainFile g;
  if (t.dilated) {
    // W = G L with G diagonal: L = G^-1 W keeps the local pattern of W (scale-free).
    const VectorXd gdiag = compiled.Value(t.G, x).diagonal();
    if (!(gdiag.minCoeff() > 0.0)) {
      g.certificate.blocks.push_back({"invalid: the dilation G is not positive", INFINITY});
      return g;
    }
    const MatrixXd L = gdiag.cwiseInverse().asDiagonal() * compiled.Value(t.Y, x);
    const MatrixXd P = compiled.Value(t.P, x) * scale;
    FillGains(d, t.formulation, alpha, P, P * L, eps, tau, mu0, 1.0 / scale, mu2, margin_factor, &g, &L);
    return g;
  }
  FillGains(d, t.formulation, alpha, compiled.Value(t.P, x) * scale, compiled.Value(t.Y, x) * scale, eps, tau, mu0,
            1.0 / scale, mu2, margin_factor, &g);
  return g;
}

DesignSummary Run(const ObserverProblem& d, const DesignOptions& options, const TheoremOneProgram& t,
                  CompiledLmiProgram* exported, sdp::Solution* sol) {
  DesignSummary summary;
  const auto start = std::chrono::steady_clock::now();
  CompiledLmiProgram compiled = t.program.Compile();
  summary.lmi_size = compiled.problem.blocks[t.decrease_block].size;
  summary.num_variables = compiled.problem.num_variables();
  auto backend = SdpBackend::Create(options.backend);
  summary.solver = backend->Solve(compiled.problem, sol);
  summary.seconds = Seconds(start);
  if (summary.solver.status == sdp::SolverStatus::kPrimalInfeasible) {
    summary.status = DesignStatus::kInfeasible;
    summary.ray = CheckInfeasibilityRay(compiled.problem, sol->Y);
    summary.message = fmt::format(
        "the LMIs of Theorem 1 ({}) are infeasible: the solver ({}) returned a dual ray, checked on its "
        "own: {}",
        ToString(t.formulation), backend->name(), summary.ray.Report());
  } else if (!sdp::IsSolutionUsable(summary.solver.status)) {
    summary.status = DesignStatus::kSolverFailed;
    summary.message = "the SDP solver reached no conclusion: " + NoConclusionReason(summary.solver);
  }
  if (exported) *exported = std::move(compiled);
  return summary;
}

}  // namespace

DesignSummary SolveTheoremOne(const ObserverProblem& d, const DesignOptions& options, GainFile* gains,
                              CompiledLmiProgram* exported) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("design options", "", error);
  const TheoremOneProgram t = BuildNormalised(d, options.formulation, options.alpha, options.solve_margin_factor);
  CompiledLmiProgram compiled;
  sdp::Solution sol;
  DesignSummary summary = Run(d, options, t, &compiled, &sol);
  if (summary.status == DesignStatus::kNotRun) {
    // User scaling (docs/paper-notes.md section 2, "Scale"): P = P'/mu1, ..., mu0 = mu0'/mu1.
    GainFile g = GainsFromNormalised(d, t, compiled, sol.x, options.alpha, options.margin_factor, 1.0 / options.mu1);
    summary.certificate = g.certificate;
    summary.mu = g.mu;
    g.solver_summary_json = SolverSummaryJson(summary.solver, options.backend.name);
    g.design_seconds = summary.seconds;
    if (g.certificate.holds) {
      summary.status = DesignStatus::kCertified;
      summary.message = fmt::format("certified by the independent recheck ({} with {})", ToString(t.formulation),
                                    options.backend.name);
      if (gains) *gains = std::move(g);
    } else {
      summary.status = DesignStatus::kRecheckFailed;
      summary.message = fmt::format(
          "the solver ({}) reports '{}', but the LMIs evaluated at its P and L = P^-1 Y do not hold with "
          "the required margin: a solver's 'solved' is not a certificate",
          options.backend.name, sdp::ToString(summary.solver.status));
    }
  }
  if (exported) *exported = std::move(compiled);
  return summary;
}

DesignSummary SolveFixedMu0(const ObserverProblem& d, const DesignOptions& options, double mu0) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("design options", "", error);
  if (!(mu0 > 0.0) || !std::isfinite(mu0)) throw InputError("design options", "mu0", "a positive number", fmt::format("{}", mu0));
  if (!options.fixed_mu0_direct) {
    // docs/lmi-derivations.md, "Conditioning": the subproblem at (alpha, mu0) is the
    // normalised problem after the exact change of variables (P, Y, eps, tau) = t (P', Y',
    // eps', tau'), mu1 = 1 / t, t = mu0 / mu0'. Solve that one (well posed: a strictly
    // infeasible alpha gives a ray there, while the compiled fixed-mu0 program is then only
    // weakly infeasible), map its solution to the scale mu0 and recheck there.
    const TheoremOneProgram t = BuildNormalised(d, options.formulation, options.alpha, options.solve_margin_factor);
    CompiledLmiProgram compiled;
    sdp::Solution sol;
    DesignSummary summary = Run(d, options, t, &compiled, &sol);
    if (summary.status == DesignStatus::kNotRun) {
      const VectorXd& x = sol.x;
      const double mu0n = compiled.Value(t.mu0_var, x)(0, 0);
      if (!(mu0n > 0.0)) {
        summary.status = DesignStatus::kSolverFailed;
        summary.message = fmt::format("the normalised problem returned mu0' = {:.3e} <= 0", mu0n);
        return summary;
      }
      const double s = mu0 / mu0n;
      const GainFile g = GainsFromNormalised(d, t, compiled, x, options.alpha, options.margin_factor, s);
      summary.certificate = g.certificate;
      summary.mu = g.mu;
      summary.status = g.certificate.holds ? DesignStatus::kCertified : DesignStatus::kRecheckFailed;
      summary.message = g.certificate.holds
                            ? fmt::format("solved (normalised, rescaled to mu0 = {:.3e}, mu1 = {:.6e}) and rechecked", mu0, 1.0 / s)
                            : "solved, but the recheck at the scale mu0 fails";
    }
    return summary;
  }
  if (d.sparsity.dilated)
    throw InputError("design options", "fixed_mu0_direct", "the normalised problem for local gains (not the direct one)");
  const TheoremOneProgram t = BuildFixedMu0(d, options.formulation, options.alpha, mu0, options.solve_margin_factor);
  CompiledLmiProgram compiled;
  sdp::Solution sol;
  DesignSummary summary = Run(d, options, t, &compiled, &sol);
  if (summary.status == DesignStatus::kNotRun) {
    const VectorXd& x = sol.x;
    const MatrixXd P = compiled.Value(t.P, x);
    const MatrixXd Y = compiled.Value(t.Y, x);
    const double eps = t.formulation == Formulation::kMultiplier ? 0.0 : compiled.Value(t.eps, x)(0, 0);
    VectorXd tau(t.tau.size());
    for (size_t k = 0; k < t.tau.size(); ++k) tau(k) = compiled.Value(t.tau[k], x)(0, 0);
    const double mu1 = compiled.Value(t.mu1, x)(0, 0);
    const double mu2 = std::max(0.0, compiled.Value(t.mu2, x)(0, 0));
    GainFile g;
    FillGains(d, t.formulation, options.alpha, P, Y, eps, tau, mu0, std::max(mu1, 1e-300), mu2,
              options.margin_factor, &g);
    summary.certificate = g.certificate;
    summary.mu = g.mu;
    summary.status = g.certificate.holds ? DesignStatus::kCertified : DesignStatus::kRecheckFailed;
    summary.message = g.certificate.holds ? "solved and rechecked" : "solved, but the recheck fails";
  }
  return summary;
}

}  // namespace rampart::design

