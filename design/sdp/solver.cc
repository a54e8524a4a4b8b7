// rampart's SDP solver, the entry point (docs/sdp-solver.md): option checks, the choice
// between the sparse (chordal) and the dense path, the main run, phase 1 and the NT
// retry. The interior-point iteration and its stages are in interior_point.h.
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
  {
    internal::InteriorPoint ipm(problem, options);
    summary = ipm.Run(solution);
  }
  internal::RunPhaseOne(problem, options, &summary, solution);
  internal::RetryWithNt(problem, options, &summary, solution);
  return summary;
}

namespace internal {

void RetryWithNt(const Problem& problem, const SolverOptions& options, SolverSummary* summary,
                 Solution* solution) {
  const bool undecided = summary->status == SolverStatus::kInsufficientProgress ||
                         summary->status == SolverStatus::kNumericalError;
  const int iterations_left = options.max_iterations - summary->iterations;
  const double seconds_left = options.max_time_seconds - summary->total_seconds;
  if (!options.retry_with_nt || options.direction != SearchDirection::kHkm || !undecided ||
      iterations_left < 1 || !(seconds_left > 0.0)) {
    return;
  }
  SolverOptions nt = options;
  nt.direction = SearchDirection::kNt;
  nt.max_iterations = iterations_left;
  nt.max_time_seconds = seconds_left;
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
  // A verdict of the retry is kept: an optimum passed the same status tests, and an
  // infeasibility certificate the same ray tests on the data as the HKM run's (the NT
  // iterates are exactly symmetric, docs/sdp-solver.md, "NT certificates"). Otherwise the
  // HKM result stands. Either way the retry's iterations, times and log rows follow the
  // earlier runs'.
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
    kept.message = fmt::format("{} (NT retry after the HKM run ended {}: {})", retry.message,
                               ToString(summary->status), summary->message);
  } else {
    kept.message += fmt::format("; an NT retry ended {} after {} iterations",
                                ToString(retry.status), retry.iterations);
  }
  AppendRun(retry, &kept);
  kept.nt_retry_ran = true;
  kept.nt_retry_status = retry.status;
  kept.nt_retry_iterations = retry.iterations;
  *summary = std::move(kept);
  if (verdict && solution != nullptr) *solution = std::move(nt_solution);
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
