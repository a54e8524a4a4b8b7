// rampart's SDP solver, the entry point (docs/sdp-solver.md): option checks, the choice
// between the sparse (chordal) and the dense path, the main run, phase 1, the retry from a
// larger start and the NT retry. The interior-point iteration and its stages are in
// interior_point.h.
//
//   primal  min c'x   s.t.  X = sum_i F_i x_i - F_0 >= 0
//   dual    max tr(F_0 Y)  s.t.  tr(F_i Y) = c_i,  Y >= 0
#include "rampart/sdp/solver.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "chordal.h"
#include "interior_point.h"

namespace rampart::sdp {

bool SolverOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(relative_gap_tolerance)) return fail("relative_gap_tolerance must be > 0");
  if (!positive(primal_infeasibility_tolerance)) {
    return fail("primal_infeasibility_tolerance must be > 0");
  }
  if (!positive(dual_infeasibility_tolerance)) {
    return fail("dual_infeasibility_tolerance must be > 0");
  }
  if (!positive(reduced_relative_gap_tolerance) ||
      reduced_relative_gap_tolerance < relative_gap_tolerance) {
    return fail("reduced_relative_gap_tolerance must be >= relative_gap_tolerance > 0");
  }
  if (!positive(reduced_infeasibility_tolerance) ||
      reduced_infeasibility_tolerance <
          std::max(primal_infeasibility_tolerance, dual_infeasibility_tolerance)) {
    return fail("reduced_infeasibility_tolerance must be >= the infeasibility tolerances");
  }
  if (!positive(infeasibility_certificate_tolerance)) {
    return fail("infeasibility_certificate_tolerance must be > 0");
  }
  if (chordal_min_order < 2) return fail("chordal_min_order must be >= 2");
  if (!(chordal_max_storage_fraction > 0.0 && chordal_max_storage_fraction <= 1.0)) {
    return fail("chordal_max_storage_fraction must be in (0, 1]");
  }
  if (!positive(certificate_margin_tolerance)) {
    return fail("certificate_margin_tolerance must be > 0");
  }
  if (dense_gram_max_order < 0) return fail("dense_gram_max_order must be >= 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(step_fraction_to_boundary > 0.0 && step_fraction_to_boundary < 1.0)) {
    return fail("step_fraction_to_boundary must be in (0, 1)");
  }
  if (!(max_time_seconds > 0.0)) return fail("max_time_seconds must be > 0");
  if (verbosity < 0) return fail("verbosity must be >= 0");
  return true;
}

SolverSummary Solve(const Problem& problem, const SolverOptions& options, Solution* solution) {
  std::string error;
  if (!problem.IsValid(&error)) throw std::invalid_argument("sdp::Solve: invalid problem: " + error);
  if (!options.IsValid(&error)) throw std::invalid_argument("sdp::Solve: invalid options: " + error);
  // The sparse path (design/sdp/chordal.cc): large sparse blocks split into cliques.
  const internal::ChordalPlan plan = internal::PlanChordal(problem, options);
  if (!plan.trees.empty()) return internal::SolveChordal(problem, options, plan, solution);
  SolverSummary summary;
  internal::Growth growth;
  {
    internal::InteriorPoint ipm(problem, options);
    summary = ipm.Run(solution);
    growth = ipm.growth();
  }
  internal::RunPhaseOne(problem, options, &summary, solution);
  internal::RetryFromLargerStart(problem, options, growth, &summary, solution);
  internal::RetryWithNt(problem, options, &summary, solution);
  return summary;
}

namespace internal {

namespace {

bool Undecided(const SolverSummary& summary) {
  return summary.status == SolverStatus::kInsufficientProgress ||
         summary.status == SolverStatus::kNumericalError;
}

/// The options of a retry: the iterations and time the earlier runs left (none left: false).
bool RetryOptions(const SolverOptions& options, const SolverSummary& summary,
                  SolverOptions* retry) {
  const int iterations_left = options.max_iterations - summary.iterations;
  const double seconds_left = options.max_time_seconds - summary.total_seconds;
  if (iterations_left < 1 || !(seconds_left > 0.0)) return false;
  *retry = options;
  retry->max_iterations = iterations_left;
  retry->max_time_seconds = seconds_left;
  return true;
}

/// The result that stands after a retry (article and name: "an NT retry", "a larger-start
/// retry"): the
/// retry's when it reached a verdict (an optimum passed the same status tests, an
/// infeasibility certificate the same ray tests on the data), else the earlier runs'.
/// Either way the retry's iterations, times and log rows follow the earlier runs', whose
/// records (phase 1, the other retry) are kept. Returns whether the retry's result stands.
bool KeepRetry(const SolverSummary& retry, const char* article, const char* name,
               SolverSummary* summary, Solution* retry_solution, Solution* solution) {
  const bool verdict = IsSolutionUsable(retry.status) || IsInfeasible(retry.status);
  SolverSummary kept = verdict ? retry : *summary;
  if (verdict) {
    kept.iterations = summary->iterations;
    kept.schur_seconds = summary->schur_seconds;
    kept.factorization_seconds = summary->factorization_seconds;
    kept.step_seconds = summary->step_seconds;
    kept.total_seconds = summary->total_seconds;
    kept.factorization_retries = summary->factorization_retries;
    kept.log = summary->log;
    kept.phase_one_ran = summary->phase_one_ran;
    kept.phase_one_status = summary->phase_one_status;
    kept.phase_one_iterations = summary->phase_one_iterations;
    kept.start_retry_ran = summary->start_retry_ran;
    kept.start_retry_status = summary->start_retry_status;
    kept.start_retry_iterations = summary->start_retry_iterations;
    kept.message = fmt::format("{} ({} after the HKM run ended {}: {})", retry.message, name,
                               ToString(summary->status), summary->message);
  } else {
    kept.message += fmt::format("; {} {} ended {} after {} iterations", article, name,
                                ToString(retry.status), retry.iterations);
  }
  AppendRun(retry, &kept);
  *summary = std::move(kept);
  if (verdict && solution != nullptr) *solution = std::move(*retry_solution);
  return verdict;
}

}  // namespace

void RetryFromLargerStart(const Problem& problem, const SolverOptions& options,
                          const Growth& growth, SolverSummary* summary, Solution* solution) {
  SolverOptions retry_options;
  if (!options.retry_from_larger_start || options.direction != SearchDirection::kHkm ||
      !Undecided(*summary) || std::max(growth.primal, growth.dual) < kRetryGrowth ||
      !RetryOptions(options, *summary, &retry_options)) {
    return;
  }
  // The infeasible-start method converges from starting points that dominate a solution
  // (X0 >= X*, Y0 >= Y*); iterates that grew by orders of magnitude before the run stalled
  // say the start was too small by at least that much (docs/sdp-solver.md, "Retry from a
  // larger start"). A side that did not grow keeps its scale.
  const double primal_scale = std::max(1.0, growth.primal);
  const double dual_scale = std::max(1.0, growth.dual);
  if (options.verbosity > 0) {
    fmt::print(stderr,
               "larger-start retry: the HKM run ended {} with ||X|| and ||Y|| up to {:.3g} and "
               "{:.3g} times the start's; again from the start scaled by them\n",
               ToString(summary->status), growth.primal, growth.dual);
  }
  Solution retry_solution;
  SolverSummary retry;
  {
    InteriorPoint ipm(problem, retry_options);
    ipm.UseLargerStart(primal_scale, dual_scale);
    retry = ipm.Run(&retry_solution);
  }
  KeepRetry(retry, "a", "larger-start retry", summary, &retry_solution, solution);
  summary->start_retry_ran = true;
  summary->start_retry_status = retry.status;
  summary->start_retry_iterations = retry.iterations;
}

void RetryWithNt(const Problem& problem, const SolverOptions& options, SolverSummary* summary,
                 Solution* solution) {
  SolverOptions nt;
  if (!options.retry_with_nt || options.direction != SearchDirection::kHkm ||
      !Undecided(*summary) || !RetryOptions(options, *summary, &nt)) {
    return;
  }
  nt.direction = SearchDirection::kNt;
  if (options.verbosity > 0) {
    fmt::print(stderr, "NT retry: the HKM run ended {}; again from the start with NT\n",
               ToString(summary->status));
  }
  Solution nt_solution;
  SolverSummary retry;
  {
    InteriorPoint ipm(problem, nt);
    retry = ipm.Run(&nt_solution);
  }
  // The NT iterates are exactly symmetric, so its certificates pass the same ray tests as
  // HKM's (docs/sdp-solver.md, "NT certificates").
  KeepRetry(retry, "an", "NT retry", summary, &nt_solution, solution);
  summary->nt_retry_ran = true;
  summary->nt_retry_status = retry.status;
  summary->nt_retry_iterations = retry.iterations;
}

}  // namespace internal

double EstimateWorkspaceBytes(const Problem& problem) {
  double block_entries = 4.0;  // phase 1's extra 2 x 2 block
  for (const BlockStructure& b : problem.blocks) {
    const double s = b.size;
    block_entries += b.type == BlockType::kDiagonal ? s : s * s;
  }
  const double m = problem.num_variables() + 1.0;
  return 8.0 * (26.0 * block_entries + 5.0 * m * m);
}

}  // namespace rampart::sdp
