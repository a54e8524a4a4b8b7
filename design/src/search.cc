// NLopt search over (alpha, log10 mu0) (include/rampart/design/search.h).
#include "rampart/design/search.h"

#include <chrono>
#include <cmath>
#include <iostream>

#include <fmt/format.h>
#include <nlopt.hpp>

#include "rampart/model/input_error.h"

namespace rampart::design {
namespace {

struct SearchState {
  const ObserverProblem* problem;
  DesignOptions base;
  const SearchOptions* options;
  SearchSummary* summary;
  std::string phase;
};

double Evaluate(SearchState& s, double alpha, double log10_mu0) {
  SearchEvaluation e;
  e.index = static_cast<int>(s.summary->evaluations.size()) + 1;
  e.phase = s.phase;
  e.alpha = alpha;
  e.mu0 = std::pow(10.0, log10_mu0);
  DesignOptions o = s.base;
  o.alpha = alpha;
  const DesignSummary d = SolveFixedMu0(*s.problem, o, e.mu0);
  e.feasible = d.is_certified();
  e.mu = e.feasible ? d.mu : 0.0;
  e.mu1 = e.feasible && e.mu0 > 0 ? (d.mu * d.mu) / e.mu0 : 0.0;
  e.status = ToString(d.status);
  e.seconds = d.seconds;
  s.summary->evaluations.push_back(e);
  if (s.options->progress)
    std::cerr << fmt::format("search {:3d} [{}] alpha = {:.5f}  mu0 = {:.3e}  ->  {}{}  ({:.2f} s)\n", e.index,
                             e.phase, alpha, e.mu0, e.feasible ? fmt::format("mu = {:.6f}", e.mu) : "infeasible",
                             e.feasible ? "" : " (" + e.status + ", penalty)", e.seconds);
  if (e.feasible && (!s.summary->found || e.mu < s.summary->best_mu)) {
    s.summary->found = true;
    s.summary->best_mu = e.mu;
    s.summary->best_alpha = alpha;
    s.summary->best_mu0 = e.mu0;
  }
  return e.feasible ? e.mu : s.options->infeasible_penalty;
}

double NloptObjective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  return Evaluate(*static_cast<SearchState*>(data), x[0], x[1]);
}

}  // namespace

bool SearchOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  if (!(0.0 < alpha_min && alpha_min < alpha_max && alpha_max < 1.0)) return fail("need 0 < alpha_min < alpha_max < 1");
  if (!(log10_mu0_min < log10_mu0_max)) return fail("need log10_mu0_min < log10_mu0_max");
  if (grid_points < 1 || max_evaluations < 0) return fail("grid_points >= 1 and max_evaluations >= 0");
  if (algorithm != "LN_BOBYQA" && algorithm != "LN_COBYLA") return fail("algorithm must be LN_BOBYQA or LN_COBYLA");
  return true;
}

SearchSummary SearchAlphaMu0(const ObserverProblem& problem, const DesignOptions& base,
                             const SearchOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("search options", "", error);
  const auto start = std::chrono::steady_clock::now();
  SearchSummary summary;
  SearchState s{&problem, base, &options, &summary, "grid"};
  // The paper's fixed constants (alpha = 0.05; mu1 only scales P), for comparison.
  summary.fixed_alpha = 0.05;
  {
    DesignOptions o = base;
    o.alpha = summary.fixed_alpha;
    const DesignSummary d = SolveTheoremOne(problem, o, nullptr);
    summary.fixed_mu = d.is_certified() ? d.mu : 0.0;
  }
  // Coarse grid in alpha (geometric), log10 mu0 at its initial value.
  for (int k = 0; k < options.grid_points; ++k) {
    const double t = options.grid_points == 1 ? 0.0 : static_cast<double>(k) / (options.grid_points - 1);
    const double alpha = std::exp(std::log(options.alpha_min) + t * (std::log(options.alpha_max) - std::log(options.alpha_min)));
    Evaluate(s, alpha, options.initial_log10_mu0);
  }
  if (options.max_evaluations > 0) {
    s.phase = options.algorithm;
    nlopt::opt opt(options.algorithm == "LN_COBYLA" ? nlopt::LN_COBYLA : nlopt::LN_BOBYQA, 2);
    opt.set_lower_bounds({options.alpha_min, options.log10_mu0_min});
    opt.set_upper_bounds({options.alpha_max, options.log10_mu0_max});
    opt.set_min_objective(NloptObjective, &s);
    opt.set_maxeval(options.max_evaluations);
    opt.set_xtol_abs({1e-4, 1e-2});
    opt.set_initial_step({0.05, 1.0});
    std::vector<double> x = {summary.found ? summary.best_alpha : options.initial_alpha,
                             summary.found ? std::log10(summary.best_mu0) : options.initial_log10_mu0};
    x[0] = std::min(std::max(x[0], options.alpha_min), options.alpha_max);
    double value = 0.0;
    try {
      const nlopt::result r = opt.optimize(x, value);
      summary.nlopt_result = fmt::format("NLopt {} returned {}", options.algorithm, static_cast<int>(r));
    } catch (const std::exception& e) {
      summary.nlopt_result = fmt::format("NLopt {} stopped: {}", options.algorithm, e.what());
    }
  }
  // The mu0 flatness probe at the best alpha (docs/paper-notes.md section 2: mu does not depend on mu0).
  if (summary.found) {
    s.phase = "mu0 probe";
    const double alpha = summary.best_alpha;
    double lo = INFINITY, hi = 0.0;
    for (double l : {options.log10_mu0_min, 0.5 * (options.log10_mu0_min + options.log10_mu0_max),
                     options.log10_mu0_max}) {
      const size_t before = summary.evaluations.size();
      Evaluate(s, alpha, l);
      const SearchEvaluation& e = summary.evaluations[before];
      if (e.feasible) {
        lo = std::min(lo, e.mu);
        hi = std::max(hi, e.mu);
      }
    }
    summary.mu0_flatness = hi > 0 ? (hi - lo) / summary.best_mu : 0.0;
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

std::string SearchSummary::Table() const {
  std::string s = fmt::format("{:>4} {:>10} {:>10} {:>12} {:>12} {:>14} {:>8}\n", "eval", "phase", "alpha", "mu0", "mu",
                              "status", "seconds");
  for (const SearchEvaluation& e : evaluations)
    s += fmt::format("{:>4} {:>10} {:>10.5f} {:>12.4e} {:>12} {:>14} {:>8.2f}\n", e.index, e.phase, e.alpha, e.mu0,
                     e.feasible ? fmt::format("{:.6f}", e.mu) : "infeasible", e.status, e.seconds);
  return s;
}

std::string SearchSummary::Csv() const {
  std::string s = "evaluation,phase,alpha,mu0,mu,mu1,feasible,status,seconds\n";
  for (const SearchEvaluation& e : evaluations)
    s += fmt::format("{},{},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{:.6f}\n", e.index, e.phase, e.alpha, e.mu0, e.mu,
                     e.mu1, e.feasible ? 1 : 0, e.status, e.seconds);
  return s;
}

std::string SearchSummary::BriefReport() const {
  if (!found) return fmt::format("search: no feasible (alpha, mu0) in {} evaluations ({:.1f} s)", evaluations.size(), seconds);
  std::string s = fmt::format("search: best mu = {:.6f} at alpha = {:.5f} (mu0 = {:.3e}) in {} evaluations, {:.1f} s",
                              best_mu, best_alpha, best_mu0, evaluations.size(), seconds);
  if (fixed_mu > 0)
    s += fmt::format("; fixed constants (alpha = {}) give mu = {:.6f}: improvement {:.2f} %", fixed_alpha, fixed_mu,
                     100.0 * (fixed_mu - best_mu) / fixed_mu);
  else
    s += fmt::format("; the fixed constants (alpha = {}) are infeasible", fixed_alpha);
  s += fmt::format("; mu0 flatness: mu varies by {:.2e} (relative) over mu0 in the probe", mu0_flatness);
  return s;
}

}  // namespace rampart::design
