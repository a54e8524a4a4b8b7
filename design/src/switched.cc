// The switched certificate (include/rampart/design/switched.h, docs/lmi-derivations.md,
// "switched: one P, one L, a rate per regime class").
#include "rampart/design/switched.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "certificate_detail.h"
#include "design_detail.h"
#include "problem_copy.h"
#include "rampart/design/lmi.h"
#include "rampart/design/sdp_backend.h"
#include "rampart/design/theorem_one.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"

namespace rampart::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// The homogeneous strictness margin m tr(P)/n I (>= m lambda_min(P) I).
AffineExpr Margin(const Variable& P, int size, double m) {
  return AffineExpr::TraceTimes(P, (m / P.rows) * MatrixXd::Identity(P.rows, P.rows), MatrixXd::Identity(size, size));
}

using detail::MaxEigenvalue;
using detail::RefuseCertificate;

double MinEigenvalue(const MatrixXd& m) {
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(0.5 * (m + m.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff();
}

/// The verdict of a solve whose solution is not usable: kInfeasible with its dual ray checked
/// on its own (`infeasible` says what is infeasible), kSolverFailed otherwise (`prefix`
/// starts the message). False, and `s` unchanged, when the solution is usable.
bool SetUnusableSolveOutcome(const sdp::Problem& problem, const sdp::Solution& sol, const std::string& solver_name,
                             const std::string& infeasible, const std::string& prefix, DesignSummary* s) {
  if (s->solver.status == sdp::SolverStatus::kPrimalInfeasible) {
    s->status = DesignStatus::kInfeasible;
    s->ray = CheckInfeasibilityRay(problem, sol.Y);
    s->message = fmt::format("{}: the solver ({}) returned a dual ray, checked on its own: {}", infeasible, solver_name,
                             s->ray.Report());
    return true;
  }
  if (sdp::IsSolutionUsable(s->solver.status)) return false;
  s->status = DesignStatus::kSolverFailed;
  s->message = prefix + "the SDP solver reached no conclusion: " + NoConclusionReason(s->solver);
  return true;
}

ObserverProblem ClassProblem(const ObserverProblem& base, const MultiplierStructure& s) {
  ObserverProblem d;
  d.A = MatrixXd::Identity(base.n(), base.n());  // unused by the multiplier LMI
  detail::CopyOutputAndDisturbanceMatrices(base, &d);
  d.gamma = 0.0;
  d.structure = s;
  return d;
}

bool SameMatrix(const MatrixXd& a, const MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  if (a.size() == 0) return true;
  const double scale = std::max(a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff());
  return (a - b).cwiseAbs().maxCoeff() <= 1e-12 * std::max(scale, 1e-300);
}

/// A switched solution in the normalised scale (mu1 = 1): P', Y' = P' L, and per class the
/// certified rate, beta_c' (with groups: max_g beta_{c,g}'), the group gains and tau_c'.
struct NormalisedSolution {
  MatrixXd P, Y;
  std::vector<double> rates, beta;
  std::vector<VectorXd> beta_groups;  ///< per class; empty entries: one ball
  std::vector<VectorXd> tau;
};

/// The disturbance groups of a switched design (docs/lmi-derivations.md, "Disturbance
/// groups"): the map of channels to groups, each group's selector E_g = diag(1 on its
/// channels) and objective weight wbar_g^2 / sum_h wbar_h^2.
struct SwitchedGroupLayout {
  bool grouped = false;
  std::vector<int> of;
  std::vector<MatrixXd> selector;
  VectorXd weight, scale;  ///< objective weights (sum 1) and wbar_g
};

SwitchedGroupLayout MakeSwitchedGroupLayout(const SwitchedOptions& o, int n, int p, int q) {
  SwitchedGroupLayout layout;
  layout.grouped = o.disturbance_groups != "single";
  if (!layout.grouped) return layout;
  if (q != n + p)
    throw InputError("--disturbance-groups", "", "the disturbance layout w = [process (n); readings (p)], q = n + p",
                     fmt::format("q = {} with n = {}, p = {}", q, n, p));
  layout.of = model::DisturbanceGroupMap(o.disturbance_groups, n, p);
  const int groups = model::NumDisturbanceGroups(layout.of);
  VectorXd channel = o.channel_scale.size() == 0 ? VectorXd(VectorXd::Ones(q)) : o.channel_scale;
  if (channel.size() != q || !channel.allFinite() || !(channel.minCoeff() >= 0.0) || !(channel.maxCoeff() > 0.0))
    throw InputError("disturbance scale", "channel_scale", fmt::format("{} finite numbers >= 0, some > 0", q),
                     fmt::format("{} entries", channel.size()));
  channel = channel.cwiseMax(1e-2 * channel.maxCoeff());
  VectorXd square = VectorXd::Zero(groups);
  for (int i = 0; i < q; ++i) square(layout.of[i]) += channel(i) * channel(i);
  layout.scale = square.cwiseSqrt();
  layout.weight = square / square.sum();
  layout.selector.assign(groups, MatrixXd::Zero(q, q));
  for (int i = 0; i < q; ++i) layout.selector[layout.of[i]](i, i) = 1.0;
  return layout;
}

/// -sum_g beta_g E_g: the w block of a class LMI with group gains.
AffineExpr GroupedWBlock(const std::vector<Variable>& beta, const SwitchedGroupLayout& layout) {
  const int q = static_cast<int>(layout.of.size());
  AffineExpr block = AffineExpr::Constant(MatrixXd::Zero(q, q));
  for (size_t g = 0; g < beta.size(); ++g) block -= beta[g] * layout.selector[g];
  return block;
}

/// The constant w block -diag(beta_{g(i)}) of a stored class (one ball: -beta I).
MatrixXd StoredWBlock(const RegimeClass& rc, const std::vector<int>& of, int q) {
  if (rc.beta_groups.size() == 0) return -rc.beta * MatrixXd::Identity(q, q);
  MatrixXd block = MatrixXd::Zero(q, q);
  for (int i = 0; i < q; ++i) block(i, i) = -rc.beta_groups(of[i]);
  return block;
}

/// User scaling P = P'/mu1 (docs/lmi-derivations.md, "Scale"), the gain file, its recheck
/// from the stored numbers, and the summary's status and message.
void FinishSwitched(const ObserverProblem& base, const std::vector<SwitchedClassInput>& classes,
                    const NormalisedSolution& ns, const DesignOptions& options, const SwitchedOptions& switched,
                    const SwitchedGroupLayout& layout, DesignSummary* summary, GainFile* gains) {
  const int n = base.n();
  const double s = 1.0 / options.mu1;
  GainFile g;
  g.formulation = "switched";
  g.P = 0.5 * (ns.P + ns.P.transpose()) * s;
  g.L = g.P.ldlt().solve(ns.Y * s);
  g.Y = g.P * g.L;
  // The multiplier LMIs do not use A, but the file keeps the one its A_source names, as
  // the multiplier formulation's files do, so that the recheck on load derives the same.
  g.A = base.A.size() != 0 ? base.A : MatrixXd::Identity(n, n);
  detail::CopyOutputAndDisturbanceMatrices(base, &g);
  g.mu1 = options.mu1;
  g.mu2 = 0.0;
  for (size_t c = 0; c < classes.size(); ++c) {
    RegimeClass rc;
    rc.spec = classes[c].spec;
    rc.region = classes[c].region;
    rc.beta = ns.beta[c] * s;
    if (layout.grouped) rc.beta_groups = ns.beta_groups[c] * s;
    rc.alpha = ns.rates[c];
    rc.multipliers = ns.tau[c] * s;
    detail::StoreStructure(classes[c].structure, &rc);
    g.classes.push_back(std::move(rc));
  }
  if (layout.grouped) {
    g.disturbance_groups = switched.disturbance_groups;
    g.disturbance_group_of = layout.of;
    g.disturbance_scale = layout.scale;
    g.disturbance_scale_source = switched.channel_scale_source;
  }
  const RegimeClass& first = g.classes.front();
  g.region = first.region;
  g.alpha = first.alpha;
  g.mu0 = first.alpha > 0.0 ? first.beta / first.alpha : 0.0;
  g.mu = std::sqrt(g.mu0 * g.mu1 + g.mu2);
  g.mu0_normalised = g.mu0 * g.mu1;
  g.certificate.margin_factor = options.margin_factor;
  {
    std::vector<MultiplierStructure> structures;
    for (const SwitchedClassInput& k : classes) structures.push_back(k.structure);
    g.certificate = RecheckSwitchedCertificate(g, structures);
  }
  g.solver_summary_json = SolverSummaryJson(summary->solver, options.backend.name);
  g.design_seconds = summary->seconds;
  summary->certificate = g.certificate;
  summary->mu = g.mu;
  if (g.certificate.holds) {
    summary->status = DesignStatus::kCertified;
    std::string rates_words;
    for (size_t c = 0; c < g.classes.size(); ++c)
      rates_words += fmt::format("{}'{}' alpha = {:.6g}", c ? ", " : "", g.classes[c].region.name, g.classes[c].alpha);
    summary->message = fmt::format("switched certificate ({} classes: {}) certified by the independent recheck",
                                   g.classes.size(), rates_words);
    if (gains) *gains = std::move(g);
  } else {
    summary->status = DesignStatus::kRecheckFailed;
    summary->message = fmt::format(
        "the solver ({}) reports '{}', but the class LMIs evaluated at its P and L = P^-1 Y do not hold with the "
        "required margin",
        options.backend.name, sdp::ToString(summary->solver.status));
  }
}

}  // namespace

std::vector<MultiplierStructure> DeriveClassStructures(const GainFile& g) {
  // The geometry depends on the network, the split ratios and xi only (the inputs u move
  // branch constants, never increments), so the file's scenario is read with its input
  // section replaced (a CSV profile need not travel with the gain file).
  nlohmann::json j = nlohmann::json::parse(g.scenario_json, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object())
    throw InputError("gain file", "scenario", "the scenario JSON the certificate was designed for", "none");
  j["inputs"] = {{"generator", nlohmann::json::object()}};
  const model::Scenario scenario = model::ParseScenario(j.dump(), "gain file scenario");
  const model::ActmModel model(scenario.network);
  model::StepInputs inputs;
  inputs.u = Eigen::VectorXd::Zero(model.num_inputs());
  inputs.beta = scenario.split_ratio;
  inputs.xi = scenario.xi;
  std::vector<MultiplierStructure> out;
  for (const RegimeClass& c : g.classes) out.push_back(BuildMultiplierStructure(model, inputs, c.region));
  return out;
}

namespace {

// The variables of one regime class in a pass of SolveSwitched.
struct SwitchedClassVars {
  std::vector<Variable> tau;
  Variable beta, gamma;
  std::vector<Variable> beta_groups;  ///< with disturbance groups, in place of beta
  bool growth = false;
};

// The LMI program of one pass of SolveSwitched (pass 0: slack -gamma_c I and P' >= Z'Z;
// pass r >= 1: slack -gamma_c P_ref and P' >= P_ref), its variables in *p_out, *y_out, *vars_out.
LmiProgram SwitchedPassProgram(const ObserverProblem& base, const std::vector<SwitchedClassInput>& classes,
                               const std::vector<ObserverProblem>& problems, const SwitchedOptions& switched,
                               const SwitchedGroupLayout& layout, double m, int pass, const MatrixXd& p_ref,
                               Variable* p_out, Variable* y_out, std::vector<SwitchedClassVars>* vars_out) {
  const int n = base.n(), q = base.q();
  LmiProgram prog;
  Variable& P = *p_out;
  Variable& Y = *y_out;
  std::vector<SwitchedClassVars>& vars = *vars_out;
  P = prog.AddSymmetric("P", n);
  Y = prog.AddFull("Y", n, base.p());
  vars.assign(classes.size(), SwitchedClassVars());
  for (size_t c = 0; c < classes.size(); ++c) {
    SwitchedClassVars& v = vars[c];
    for (int k = 0; k < classes[c].structure.num_free(); ++k)
      v.tau.push_back(prog.AddScalar(fmt::format("class{}_tau_{}", c + 1, k + 1)));
    if (layout.grouped) {
      for (int k = 0; k < static_cast<int>(layout.selector.size()); ++k)
        v.beta_groups.push_back(prog.AddScalar(fmt::format("class{}_beta_group_{}", c + 1, k + 1)));
    } else {
      v.beta = prog.AddScalar(fmt::format("class{}_beta", c + 1));
    }
    v.growth = classes[c].allow_growth;
    if (v.growth) v.gamma = prog.AddScalar(fmt::format("class{}_gamma", c + 1));
  }
  const MatrixXd slack_shape = pass == 0 ? MatrixXd(MatrixXd::Identity(n, n)) : p_ref;
  for (size_t c = 0; c < classes.size(); ++c) {
    const SwitchedClassVars& v = vars[c];
    const AffineExpr extra = v.growth ? -(v.gamma * slack_shape) : AffineExpr();
    const AffineExpr w_block =
        layout.grouped ? GroupedWBlock(v.beta_groups, layout) : -(v.beta * MatrixXd::Identity(q, q));
    BlockLmi lmi = MultiplierDecreaseLmi(problems[c], classes[c].alpha, P, Y, v.tau, w_block, extra);
    lmi.AddToWhole(Margin(P, lmi.size(), m));
    prog.AddLmi(std::move(lmi));
  }
  BlockLmi output("output (LMI 2, Schur form at mu1 = 1)", {n});
  const MatrixXd floor = pass == 0 ? MatrixXd(base.Z.transpose() * base.Z) : p_ref;
  output.Set(0, 0, AffineExpr::Constant(floor) - AffineExpr(P) + Margin(P, n, m));
  prog.AddLmi(std::move(output));
  for (const SwitchedClassVars& v : vars) {
    for (const Variable& t : v.tau) prog.AddNonnegative(t);
    if (layout.grouped) {
      for (size_t k = 0; k < v.beta_groups.size(); ++k) {
        prog.AddNonnegative(v.beta_groups[k]);
        prog.AddObjective(v.beta_groups[k], layout.weight(k));
      }
    } else {
      prog.AddNonnegative(v.beta);
      prog.AddObjective(v.beta, 1.0);
    }
    if (v.growth) {
      prog.AddNonnegative(v.gamma);
      prog.AddObjective(v.gamma, pass == 0 ? switched.growth_weight : switched.refined_growth_weight);
    }
  }
  return prog;
}

// The solution of the last pass with its certified rates, multipliers clamped at 0.
NormalisedSolution SwitchedSolution(const CompiledLmiProgram& compiled, const sdp::Solution& sol,
                                    const SwitchedGroupLayout& layout, const MatrixXd& p_ref,
                                    const std::vector<double>& rates, const Variable& Y,
                                    const std::vector<SwitchedClassVars>& vars) {
  NormalisedSolution ns;
  ns.P = p_ref;
  ns.Y = compiled.Value(Y, sol.x);
  ns.rates = rates;
  for (size_t c = 0; c < vars.size(); ++c) {
    const SwitchedClassVars& v = vars[c];
    if (layout.grouped) {
      VectorXd bg(v.beta_groups.size());
      for (size_t k = 0; k < v.beta_groups.size(); ++k)
        bg(k) = std::max(0.0, compiled.Value(v.beta_groups[k], sol.x)(0, 0));
      ns.beta.push_back(bg.maxCoeff());
      ns.beta_groups.push_back(std::move(bg));
    } else {
      ns.beta.push_back(std::max(0.0, compiled.Value(v.beta, sol.x)(0, 0)));
      ns.beta_groups.emplace_back();
    }
    Eigen::VectorXd tau(v.tau.size());
    for (size_t k = 0; k < v.tau.size(); ++k) tau(k) = std::max(0.0, compiled.Value(v.tau[k], sol.x)(0, 0));
    ns.tau.push_back(std::move(tau));
  }
  return ns;
}

}  // namespace

DesignSummary SolveSwitched(const ObserverProblem& base, const std::vector<SwitchedClassInput>& classes,
                            const DesignOptions& options, const SwitchedOptions& switched, GainFile* gains,
                            CompiledLmiProgram* exported) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("design options", "", error);
  if (classes.empty()) throw InputError("switched design", "classes", "at least one regime class", "none");
  if (!(switched.growth_weight > 0.0) || !std::isfinite(switched.growth_weight))
    throw InputError("switched design", "growth_weight", "a positive number", fmt::format("{}", switched.growth_weight));
  for (size_t c = 0; c < classes.size(); ++c)
    if (!(classes[c].alpha < 1.0) || !std::isfinite(classes[c].alpha))
      throw InputError("switched design", fmt::format("class {} alpha", c + 1), "a number below 1",
                       fmt::format("{}", classes[c].alpha));
  const auto start = std::chrono::steady_clock::now();
  const int n = base.n(), q = base.q();
  const double m = options.solve_margin_factor;

  const SwitchedGroupLayout layout = MakeSwitchedGroupLayout(switched, n, base.p(), q);
  std::vector<ObserverProblem> problems;
  for (size_t c = 0; c < classes.size(); ++c) {
    problems.push_back(ClassProblem(base, classes[c].structure));
    problems.back().Validate(Formulation::kMultiplier);
  }
  // Pass 0: the growth slack is -gamma_c I and the normalisation P' >= Z'Z, so the rate
  // is alpha_c - gamma_c / lambda_min(P). Pass r >= 1 (docs/lmi-derivations.md,
  // "switched", refinement): with P_ref the P' of the previous pass, the slack is
  // -gamma_c P_ref and P' >= P_ref, so -gamma_c P_ref >= -gamma_c P' and the rate is
  // alpha_c - gamma_c; the previous solution is feasible (P' = P_ref, gamma_c scaled by
  // 1 / lambda_min), so no pass is worse than the one before.
  bool any_growth = false;
  for (const SwitchedClassInput& k : classes) any_growth = any_growth || k.allow_growth;
  const int passes = 1 + (any_growth ? std::max(0, switched.refinements) : 0);
  DesignSummary summary;
  CompiledLmiProgram compiled;
  sdp::Solution sol;
  MatrixXd p_ref;
  std::vector<double> rates(classes.size());
  Variable P, Y;
  std::vector<SwitchedClassVars> vars;
  for (int pass = 0; pass < passes; ++pass) {
    LmiProgram prog = SwitchedPassProgram(base, classes, problems, switched, layout, m, pass, p_ref, &P, &Y, &vars);
    DesignSummary attempt;
    CompiledLmiProgram attempt_compiled = prog.Compile();
    attempt.lmi_size = 0;
    for (size_t c = 0; c < classes.size(); ++c) attempt.lmi_size += attempt_compiled.problem.blocks[c].size;
    attempt.num_variables = attempt_compiled.problem.num_variables();
    auto backend = SdpBackend::Create(options.backend);
    sdp::Solution attempt_sol;
    attempt.solver = backend->Solve(attempt_compiled.problem, &attempt_sol);
    // A later pass that fails keeps the previous pass (its solution is certified below).
    if (pass > 0 && !sdp::IsSolutionUsable(attempt.solver.status)) break;
    SetUnusableSolveOutcome(attempt_compiled.problem, attempt_sol, backend->name(),
                            fmt::format("the LMIs of the switched certificate ({} classes) are infeasible", classes.size()),
                            "", &attempt);
    summary = attempt;
    compiled = std::move(attempt_compiled);
    sol = std::move(attempt_sol);
    if (summary.status != DesignStatus::kNotRun) break;
    const MatrixXd Pn = compiled.Value(P, sol.x);
    const double p_min = MinEigenvalue(Pn);
    for (size_t c = 0; c < classes.size(); ++c) {
      const double gamma = vars[c].growth ? std::max(0.0, compiled.Value(vars[c].gamma, sol.x)(0, 0)) : 0.0;
      // -gamma I >= -(gamma / lambda_min(P)) P, and -gamma P_ref >= -gamma P when P >= P_ref.
      const double loss = gamma <= 0.0 ? 0.0 : pass == 0 ? (p_min > 0.0 ? gamma / p_min : INFINITY) : gamma;
      rates[c] = classes[c].alpha - loss;
    }
    p_ref = 0.5 * (Pn + Pn.transpose());
    if (switched.progress)
      switched.progress(fmt::format("switched design: pass {} of {}: {}, rates {}, {:.1f} s", pass + 1, passes,
                                    sdp::ToString(summary.solver.status),
                                    fmt::join(rates, ", "),
                                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary.status == DesignStatus::kNotRun) {
    const NormalisedSolution ns = SwitchedSolution(compiled, sol, layout, p_ref, rates, Y, vars);
    FinishSwitched(base, classes, ns, options, switched, layout, &summary, gains);
  }
  if (exported) *exported = std::move(compiled);
  return summary;
}

DesignSummary SolveSwitchedForGain(const ObserverProblem& base, const std::vector<SwitchedClassInput>& classes,
                                   const GainFile& gain, const DesignOptions& options, const SwitchedOptions& switched,
                                   GainFile* gains) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("design options", "", error);
  if (classes.empty()) throw InputError("switched design", "classes", "at least one regime class", "none");
  const int n = base.n(), q = base.q();
  if (gain.P.rows() != n || gain.L.rows() != n || gain.L.cols() != base.p())
    throw InputError("switched design", "gain", fmt::format("P n x n and L n x p (n = {}, p = {})", n, base.p()),
                     fmt::format("P {} x {}, L {} x {}", gain.P.rows(), gain.P.cols(), gain.L.rows(), gain.L.cols()));
  const auto start = std::chrono::steady_clock::now();
  // The normalised scale of the given gain: P' = mu1 P, Y' = P' L (LMI 1 is homogeneous).
  NormalisedSolution ns;
  ns.P = 0.5 * (gain.P + gain.P.transpose()) * gain.mu1;
  ns.Y = ns.P * gain.L;
  const double m = options.solve_margin_factor;
  const MatrixXd margin = (m * ns.P.trace() / n) * MatrixXd::Identity(1, 1);
  const SwitchedGroupLayout layout = MakeSwitchedGroupLayout(switched, n, base.p(), q);
  DesignSummary summary;
  summary.lmi_size = 0;
  for (size_t c = 0; c < classes.size(); ++c) {
    const ObserverProblem d = ClassProblem(base, classes[c].structure);
    d.Validate(Formulation::kMultiplier);
    LmiProgram prog;
    std::vector<Variable> tau;
    for (int k = 0; k < classes[c].structure.num_free(); ++k)
      tau.push_back(prog.AddScalar(fmt::format("class{}_tau_{}", c + 1, k + 1)));
    Variable beta;
    std::vector<Variable> beta_groups;
    if (layout.grouped) {
      for (int k = 0; k < static_cast<int>(layout.selector.size()); ++k)
        beta_groups.push_back(prog.AddScalar(fmt::format("class{}_beta_group_{}", c + 1, k + 1)));
    } else {
      beta = prog.AddScalar(fmt::format("class{}_beta", c + 1));
    }
    const bool growth = classes[c].allow_growth;
    Variable gamma;
    if (growth) gamma = prog.AddScalar(fmt::format("class{}_gamma", c + 1));  // free: a decay is allowed too
    const AffineExpr extra = growth ? -(gamma * ns.P) : AffineExpr();
    const AffineExpr w_block = layout.grouped ? GroupedWBlock(beta_groups, layout) : -(beta * MatrixXd::Identity(q, q));
    BlockLmi lmi = MultiplierDecreaseLmi(d, classes[c].alpha, AffineExpr::Constant(ns.P), AffineExpr::Constant(ns.Y), tau,
                                         w_block, extra);
    lmi.AddToWhole(AffineExpr::Constant(margin(0, 0) * MatrixXd::Identity(lmi.size(), lmi.size())));
    summary.lmi_size += lmi.size();
    prog.AddLmi(std::move(lmi));
    for (const Variable& t : tau) prog.AddNonnegative(t);
    if (layout.grouped) {
      for (size_t k = 0; k < beta_groups.size(); ++k) {
        prog.AddNonnegative(beta_groups[k]);
        prog.AddObjective(beta_groups[k], layout.weight(k));
      }
    } else {
      prog.AddNonnegative(beta);
      prog.AddObjective(beta, 1.0);
    }
    if (growth) prog.AddObjective(gamma, switched.refined_growth_weight);
    const CompiledLmiProgram compiled = prog.Compile();
    summary.num_variables += compiled.problem.num_variables();
    auto backend = SdpBackend::Create(options.backend);
    sdp::Solution sol;
    summary.solver = backend->Solve(compiled.problem, &sol);
    const std::string label = fmt::format("class {} '{}'", c + 1, classes[c].region.name);
    if (SetUnusableSolveOutcome(
            compiled.problem, sol, backend->name(),
            fmt::format("{}: no multipliers make the given gain's P, L satisfy the class LMI at alpha = {}", label,
                        classes[c].alpha),
            label + ": ", &summary))
      break;
    const double g_value = growth ? compiled.Value(gamma, sol.x)(0, 0) : 0.0;
    ns.rates.push_back(classes[c].alpha - g_value);
    if (layout.grouped) {
      VectorXd bg(beta_groups.size());
      for (size_t k = 0; k < beta_groups.size(); ++k) bg(k) = std::max(0.0, compiled.Value(beta_groups[k], sol.x)(0, 0));
      ns.beta.push_back(bg.maxCoeff());
      ns.beta_groups.push_back(std::move(bg));
    } else {
      ns.beta.push_back(std::max(0.0, compiled.Value(beta, sol.x)(0, 0)));
      ns.beta_groups.emplace_back();
    }
    VectorXd t(tau.size());
    for (size_t k = 0; k < tau.size(); ++k) t(k) = std::max(0.0, compiled.Value(tau[k], sol.x)(0, 0));
    ns.tau.push_back(std::move(t));
    if (switched.progress)
      switched.progress(fmt::format("switched design for the given gain: class {} of {} '{}': {}, rate {:.6g}, {:.1f} s",
                                    c + 1, classes.size(), classes[c].region.name, sdp::ToString(summary.solver.status),
                                    ns.rates.back(),
                                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary.status == DesignStatus::kNotRun) {
    DesignOptions scaled = options;
    scaled.mu1 = gain.mu1;
    FinishSwitched(base, classes, ns, scaled, switched, layout, &summary, gains);
  }
  return summary;
}

Certificate RecheckSwitchedCertificate(const GainFile& g) {
  // The branch geometry of each class is derived from the file's scenario and the class's
  // region, and must equal the stored one: a geometry that does not belong to the region
  // (a decay claimed on a larger region with a smaller region's geometry) fails here.
  std::vector<MultiplierStructure> derived;
  auto fail = [&](const std::string& why) {
    Certificate cert;
    cert.margin_factor = g.certificate.margin_factor;
    cert.blocks.push_back({"invalid: " + why, INFINITY});
    return cert;
  };
  try {
    derived = DeriveClassStructures(g);
  } catch (const std::exception& e) {
    return fail(std::string("the branch geometry cannot be derived from the file's scenario: ") + e.what());
  }
  for (size_t c = 0; c < g.classes.size(); ++c) {
    const MultiplierStructure stored = detail::StoredStructureOf(g.classes[c]);
    const MultiplierStructure& d = derived[c];
    if (!SameMatrix(stored.a_eff, d.a_eff) || !SameMatrix(stored.d_free, d.d_free) ||
        !SameMatrix(stored.branch_a, d.branch_a) || !SameMatrix(stored.branch_b, d.branch_b))
      return fail(fmt::format(
          "class {} '{}': the stored branch geometry differs from the one derived from the scenario and the "
          "class's region",
          c + 1, g.classes[c].region.name));
  }
  return RecheckSwitchedCertificate(g, derived);
}

Certificate RecheckSwitchedCertificate(const GainFile& g, const std::vector<MultiplierStructure>& structures) {
  Certificate cert;
  cert.margin_factor = g.certificate.margin_factor;
  auto fail = [&](const std::string& why) { return RefuseCertificate(why, &cert); };
  if (g.formulation != "switched") return fail("formulation '" + g.formulation + "' is not 'switched'");
  const int n = static_cast<int>(g.P.rows());
  if (const std::string why = StoredGainProblem(g); !why.empty()) return fail(why);
  if (g.classes.empty()) return fail("no regime class");
  if (structures.size() != g.classes.size()) return fail("one branch geometry per class expected");
  if (!(g.mu1 > 0.0 && std::isfinite(g.mu1) && g.mu2 >= 0.0 && g.mu0 >= 0.0)) return fail("mu1 > 0, mu0, mu2 >= 0 expected");
  if (std::abs(g.mu - std::sqrt(g.mu0 * g.mu1 + g.mu2)) > 1e-9 * std::max(1.0, g.mu))
    return fail("mu differs from sqrt(mu0 mu1 + mu2)");
  const RegimeClass& first = g.classes.front();
  // Class 0 carries the top-level claim (alpha, mu0, region) of an ordinary gain file.
  if (!(g.alpha > 0.0 && g.alpha < 1.0)) return fail("alpha outside (0, 1)");
  if (first.alpha != g.alpha) return fail("class 1's alpha differs from the top-level alpha");
  if (!(first.beta <= g.alpha * g.mu0 * (1.0 + 1e-12))) return fail("class 1's beta exceeds alpha mu0");
  if (first.region.lower.size() != g.region.lower.size() || first.region.upper.size() != g.region.upper.size() ||
      first.region.lower != g.region.lower || first.region.upper != g.region.upper || first.region.allowed != g.region.allowed)
    return fail("class 1's region differs from the top-level region");
  const MatrixXd P = 0.5 * (g.P + g.P.transpose());
  const MatrixXd Yv = P * g.L;  // Y := P L from the stored L and P
  cert.p_min_eigenvalue = MinEigenvalue(P);
  cert.required_margin = cert.margin_factor * cert.p_min_eigenvalue;
  cert.holds = cert.p_min_eigenvalue > 0.0;
  ObserverProblem base;
  base.A = MatrixXd::Identity(n, n);
  detail::CopyOutputAndDisturbanceMatrices(g, &base);
  if (base.Bw.rows() != n || base.Dw.rows() != g.C.rows() || base.Dw.cols() != base.Bw.cols() || base.Z.cols() != n)
    return fail("inconsistent sizes of Bw, Dw, Z");
  const int q = static_cast<int>(g.Bw.cols());
  // Disturbance groups (docs/lmi-derivations.md, "Disturbance groups"): the map is rebuilt
  // from the mode and the sizes, never read from the file.
  const bool grouped = g.disturbance_groups != "single";
  std::vector<int> group_of;
  if (grouped) {
    if (q != n + static_cast<int>(g.C.rows())) return fail("disturbance groups need q = n + p");
    try {
      group_of = model::DisturbanceGroupMap(g.disturbance_groups, n, static_cast<int>(g.C.rows()));
    } catch (const std::exception& e) {
      return fail(e.what());
    }
    if (group_of != g.disturbance_group_of)
      return fail(fmt::format("the stored disturbance group map differs from the one of mode '{}'", g.disturbance_groups));
  }
  const int groups = grouped ? model::NumDisturbanceGroups(group_of) : 0;
  for (size_t c = 0; c < g.classes.size(); ++c) {
    const RegimeClass& rc = g.classes[c];
    const std::string label = fmt::format("class {} '{}'", c + 1, rc.region.name);
    if (!(rc.alpha < 1.0) || !std::isfinite(rc.alpha)) return fail(label + ": alpha must be a number below 1");
    if (!(rc.beta >= 0.0) || !std::isfinite(rc.beta)) return fail(label + ": beta must be a finite number >= 0");
    if (rc.beta_groups.size() != groups)
      return fail(label + fmt::format(": {} group gains expected, {} stored", groups, rc.beta_groups.size()));
    if (grouped) {
      if (!rc.beta_groups.allFinite() || !(rc.beta_groups.minCoeff() >= 0.0))
        return fail(label + ": group gains must be finite numbers >= 0");
      // beta carries the one-ball claim of readers that ignore the groups: -beta I <= -diag(beta_g).
      if (!(rc.beta >= rc.beta_groups.maxCoeff())) return fail(label + ": beta is below the largest group gain");
    }
    if (rc.region.lower.size() != n || rc.region.upper.size() != n) return fail(label + ": region box of size n expected");
    const ObserverProblem d = ClassProblem(base, structures[c]);
    try {
      d.Validate(Formulation::kMultiplier);
    } catch (const std::exception& e) {
      return fail(label + ": " + e.what());
    }
    if (rc.multipliers.size() != structures[c].num_free()) return fail(label + ": one multiplier per free min node expected");
    if (rc.multipliers.size() > 0 && !(rc.multipliers.minCoeff() >= 0.0)) return fail(label + ": a negative multiplier");
    LmiProgram prog;
    const Variable Pv = prog.AddSymmetric("P", n);
    const Variable Yvar = prog.AddFull("Y", n, static_cast<int>(g.C.rows()));
    std::vector<Variable> tau;
    for (int k = 0; k < structures[c].num_free(); ++k) tau.push_back(prog.AddScalar(fmt::format("tau_{}", k + 1)));
    prog.AddLmi(MultiplierDecreaseLmi(d, rc.alpha, Pv, Yvar, tau,
                                      grouped ? AffineExpr::Constant(StoredWBlock(rc, group_of, q))
                                              : AffineExpr::Identity(q, -rc.beta),
                                      AffineExpr()));
    const CompiledLmiProgram compiled = prog.Compile();
    VectorXd x = VectorXd::Zero(compiled.problem.num_variables());
    compiled.SetValue(Pv, P, x);
    compiled.SetValue(Yvar, Yv, x);
    for (size_t k = 0; k < tau.size(); ++k) compiled.SetValue(tau[k], MatrixXd::Constant(1, 1, rc.multipliers(k)), x);
    cert.blocks.push_back({fmt::format("decrease ({}, alpha = {:.6g}, beta = {:.6g}{})", label, rc.alpha, rc.beta,
                                       grouped ? fmt::format(", {} group gains", groups) : std::string()),
                           MaxEigenvalue(compiled.LmiValue(0, x))});
  }
  cert.blocks.push_back({"output (LMI 2, Schur form Z'Z/mu1 - P)", MaxEigenvalue(g.Z.transpose() * g.Z / g.mu1 - P)});
  for (const Certificate::Block& b : cert.blocks)
    if (!(b.max_eigenvalue <= -cert.required_margin)) cert.holds = false;
  return cert;
}

}  // namespace rampart::design
