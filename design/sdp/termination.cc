// Termination stage of the interior-point solver (docs/sdp-solver.md, "Status tests"):
// the best iterate, the stopping tests in their order (each returns a status or lets
// the iteration go on) and the final status of a run that stopped undecided.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "interior_point.h"

namespace rampart::sdp::internal {

double InteriorPoint::ScaledMeasure() const {
  return std::max({measures_.relative_gap / options_.relative_gap_tolerance,
                   measures_.primal_infeasibility / options_.primal_infeasibility_tolerance,
                   measures_.dual_infeasibility / options_.dual_infeasibility_tolerance});
}

// The best iterate so far, in units of the tolerances, is restored at the end if the run
// ends worse (as CSDP does).
void InteriorPoint::RecordBestIterate() {
  const double scaled = ScaledMeasure();
  if (scaled < progress_.best_scaled) {
    progress_.best_scaled = scaled;
    best_x_ = x_;
    for (int b = 0; b < nb_; ++b) {
      best_X_.blocks[b] = X_.blocks[b];
      best_Y_.blocks[b] = Y_.blocks[b];
    }
  }
  progress_.best_dual_infeasibility =
      std::min(progress_.best_dual_infeasibility, measures_.dual_infeasibility);
  // Near the end, step lengths decide whether the tolerances are met: compute them exactly.
  exact_steps_ = progress_.best_scaled < 1e4;
}

std::optional<Termination> InteriorPoint::CheckTermination(int iteration,
                                                           Clock::time_point start) {
  const Measures& r = measures_;
  if (!std::isfinite(r.primal_objective) || !std::isfinite(r.dual_objective) ||
      !std::isfinite(r.mu)) {
    return Termination{SolverStatus::kNumericalError, "the iterates are not finite"};
  }
  if (r.relative_gap <= options_.relative_gap_tolerance &&
      r.primal_infeasibility <= options_.primal_infeasibility_tolerance &&
      r.dual_infeasibility <= options_.dual_infeasibility_tolerance) {
    return Termination{SolverStatus::kSolved,
                       "relative gap and infeasibilities below the tolerances"};
  }
  if (std::optional<Termination> certificate = CheckCertificates()) return certificate;
  const double measure = std::max({r.relative_gap, r.primal_infeasibility, r.dual_infeasibility});
  if (measure < 0.5 * progress_.best_measure) {
    progress_.best_measure = measure;
    progress_.best_iteration = iteration;
  }
  const double infeasibility = std::max(r.primal_infeasibility, r.dual_infeasibility);
  if (r.mu < 0.5 * progress_.mu_mark && infeasibility <= progress_.mu_mark_infeasibility) {
    progress_.mu_mark = r.mu;
    progress_.mu_mark_infeasibility = infeasibility;
    progress_.best_iteration = iteration;
  }
  if (iteration >= options_.max_iterations) {
    return Termination{SolverStatus::kMaxIterations,
                       fmt::format("{} iterations", options_.max_iterations)};
  }
  if (Seconds(start, Clock::now()) > options_.max_time_seconds) {
    return Termination{SolverStatus::kMaxTime, fmt::format("{} s", options_.max_time_seconds)};
  }
  return CheckProgress(iteration);
}

// CSDP's "stuck" exits: no halving of max(gap, pinf, dinf) nor of mu (without a rise of
// max(pinf, dinf)) in 10 iterations, or, in the end game, of the scaled measure in
// kStallIterations iterations.
std::optional<Termination> InteriorPoint::CheckProgress(int iteration) {
  const Measures& r = measures_;
  Progress& p = progress_;
  // A dual ray in the making (tr(F_0 Y) growing, ||A*(Y)|| / tr(F_0 Y) below the screen
  // and at least halving per iteration) counts as progress: the ratio test is about to
  // decide, which is cheaper than the phase-1 solve.
  const double ray_ratio =
      r.dual_objective > 0.0 ? aty_.head(k_).norm() / r.dual_objective : kInfinity;
  if (ray_ratio <= kRayRatio && ray_ratio < 0.5 * p.previous_ray_ratio) {
    p.best_iteration = iteration;
  }
  p.previous_ray_ratio = ray_ratio;
  if (iteration - p.best_iteration > 10) {
    return Termination{SolverStatus::kInsufficientProgress,
                       "neither the residuals nor mu halved in 10 iterations"};
  }
  // End-game stall: once the best iterate meets the reduced tolerances, kStallIterations
  // iterations without halving the scaled measure end the run (the best iterate is
  // returned, so the status becomes AlmostSolved). The count starts at the first iterate
  // that meets the reduced tolerances.
  const bool reduced_met = r.relative_gap <= options_.reduced_relative_gap_tolerance &&
                           r.primal_infeasibility <= options_.reduced_infeasibility_tolerance &&
                           r.dual_infeasibility <= options_.reduced_infeasibility_tolerance;
  const double scaled = ScaledMeasure();
  if ((reduced_met && p.stall_iteration < 0) ||
      (p.stall_iteration >= 0 && scaled < 0.5 * p.stall_mark)) {
    p.stall_mark = scaled;
    p.stall_iteration = iteration;
  }
  if (p.stall_iteration >= 0 && iteration - p.stall_iteration >= kStallIterations) {
    return Termination{SolverStatus::kInsufficientProgress,
                       fmt::format("no progress in the last {} iterations of the end game",
                                   kStallIterations)};
  }
  return std::nullopt;
}

void InteriorPoint::FinalStatus(Termination* end) {
  const bool verdict = end->status == SolverStatus::kSolved || IsInfeasible(end->status);
  if (verdict) return;
  // An undecided run returns the best iterate seen when the last one is not as good.
  if (std::isfinite(progress_.best_scaled) && !(ScaledMeasure() <= progress_.best_scaled)) {
    x_ = best_x_;
    for (int b = 0; b < nb_; ++b) {
      X_.blocks[b] = best_X_.blocks[b];
      Y_.blocks[b] = best_Y_.blocks[b];
    }
    UpdateResiduals(/*restore_dual=*/false);
    end->message += "; returning the best iterate";
  }
  const Measures& r = measures_;
  if (!progress_.rounding_level && r.relative_gap <= options_.reduced_relative_gap_tolerance &&
      r.primal_infeasibility <= options_.reduced_infeasibility_tolerance &&
      r.dual_infeasibility <= options_.reduced_infeasibility_tolerance) {
    end->message = fmt::format("{} ({}); the reduced tolerances are met", ToString(end->status),
                               end->message);
    end->status = SolverStatus::kAlmostSolved;
  }
}

}  // namespace rampart::sdp::internal
