// Primal-dual interior-point solver for the SDPA standard form of problem.h
// (docs/sdp-solver.md: the method, the direction, the infeasibility tests).
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "rampart/sdp/problem.h"

namespace rampart::sdp {

/// How a solve ended. Each value states its exact test (docs/sdp-solver.md, "Status
/// tests"); gap, pinf and dinf are SolverSummary's relative_gap, primal_infeasibility and
/// dual_infeasibility. Callers ask IsSolutionUsable() and IsInfeasible() rather than
/// comparing values by hand.
enum class SolverStatus {
  /// Solve was not called (the default of SolverSummary::status and phase_one_status).
  kNotRun,
  /// gap <= relative_gap_tolerance, pinf <= primal_infeasibility_tolerance and
  /// dinf <= dual_infeasibility_tolerance at the returned iterate.
  kSolved,
  /// The run stopped for another reason than a verdict (limits, no progress, numerical
  /// trouble) and the returned iterate meets the reduced tolerances:
  /// gap <= reduced_relative_gap_tolerance, pinf and dinf <= reduced_infeasibility_tolerance.
  kAlmostSolved,
  /// A dual improving ray certifies that no x has sum F_i x_i - F_0 >= 0: Solution::Y >= 0
  /// with tr(F_0 Y) = 1 and ||(tr(F_i Y))_i||_2 = certificate_residual <=
  /// infeasibility_certificate_tolerance, and certificate_margin above rounding.
  kPrimalInfeasible,
  /// A primal improving ray certifies that no Y >= 0 has tr(F_i Y) = c_i: Solution::x with
  /// c'x = -1 and sum F_i x_i >= 0 to within certificate_residual, margin above rounding.
  kDualInfeasible,
  /// max_iterations iterations were done without a verdict.
  kMaxIterations,
  /// More than max_time_seconds elapsed without a verdict.
  kMaxTime,
  /// The Schur complement could not be factored even regularised, an iterate or a search
  /// direction was not finite, or no step kept X and Y positive definite.
  kNumericalError,
  /// neither max(gap, pinf, dinf) nor mu halved in 10 iterations, or the end game stalled for 5
  /// iterations, or a certificate was refused because its margin is at rounding level.
  kInsufficientProgress,
};

/// Whether x, X and Y are an optimum to within the (reduced) tolerances: kSolved or
/// kAlmostSolved.
[[nodiscard]] constexpr bool IsSolutionUsable(SolverStatus status) {
  return status == SolverStatus::kSolved || status == SolverStatus::kAlmostSolved;
}
/// Whether the run ended with an infeasibility certificate: kPrimalInfeasible (Solution::Y
/// is the ray) or kDualInfeasible (Solution::x is the ray).
[[nodiscard]] constexpr bool IsInfeasible(SolverStatus status) {
  return status == SolverStatus::kPrimalInfeasible || status == SolverStatus::kDualInfeasible;
}

std::string ToString(SolverStatus status);
/// Parses the names printed by ToString ("Solved", ...); returns false when unknown.
bool FromString(const std::string& name, SolverStatus* status);

enum class SchurFactorization { kAutomatic, kDenseCholesky, kSparseCholmod };
std::string ToString(SchurFactorization f);

enum class SearchDirection { kHkm, kNt };
std::string ToString(SearchDirection d);
/// Parses "hkm" / "nt" (case-insensitive); returns false when unknown.
bool FromString(const std::string& name, SearchDirection* direction);

inline std::ostream& operator<<(std::ostream& os, SolverStatus s) { return os << ToString(s); }
inline std::ostream& operator<<(std::ostream& os, SchurFactorization f) { return os << ToString(f); }
inline std::ostream& operator<<(std::ostream& os, SearchDirection d) { return os << ToString(d); }

/// Chordal conversion of large sparse blocks (docs/sdp-solver.md, "Sparse path").
enum class ChordalMode {
  kAutomatic,  ///< convert a block of order >= chordal_min_order when its cliques are small
  kOff,        ///< solve the problem as given
  kOn,         ///< convert every symmetric block of order >= 2 that splits into cliques
};
std::string ToString(ChordalMode mode);
/// Parses "auto", "off", "on"; returns false when unknown.
bool FromString(const std::string& name, ChordalMode* mode);

/// How the corrector's target mu is chosen (docs/sdp-solver.md, "Method").
enum class CenteringRule {
  kAdaptive,  ///< CSDP's rule from the predictor's mu (default)
  kMehrotra,  ///< sigma = (mu_aff / mu)^3
};

struct SolverOptions {
  double relative_gap_tolerance = 1e-8;
  double primal_infeasibility_tolerance = 1e-8;  ///< relative
  double dual_infeasibility_tolerance = 1e-8;    ///< relative
  double reduced_relative_gap_tolerance = 1e-5;  ///< for kAlmostSolved
  double reduced_infeasibility_tolerance = 1e-5; ///< for kAlmostSolved
  double infeasibility_certificate_tolerance = 1e-8;
  /// A certificate is a verdict only when its proven margin (SolverSummary::
  /// certificate_margin) exceeds this, relative: 1 / tr(Y) > tol (1 + ||F_0||_F) for a
  /// dual ray, 1 / ||x||_2 > tol (1 + ||c||_2) for a primal ray (docs/sdp-solver.md,
  /// "Certificate margin"). Below it the run ends kInsufficientProgress.
  double certificate_margin_tolerance = 1e-12;
  int max_iterations = 100;
  /// Steps are this fraction of the largest step that keeps X and Y positive definite.
  double step_fraction_to_boundary = 0.98;
  double max_time_seconds = 1e10;
  SearchDirection direction = SearchDirection::kHkm;
  /// With the HKM direction: when the run (and phase 1, if it ran) ends
  /// kInsufficientProgress or kNumericalError, solve again from the start with the NT
  /// direction in the iterations left, and keep that run when it reaches a verdict
  /// (docs/sdp-solver.md, "Retry with the NT direction").
  bool retry_with_nt = true;
  /// When the HKM run (and phase 1, if it ran) ends kInsufficientProgress or
  /// kNumericalError after its iterates outgrew the starting point (||X||_F or ||Y||_F at
  /// least 100 times the start's), solve again, before the NT retry, from the starting
  /// point scaled by that growth, with the conjugate-gradient refinement of the dual
  /// direction on every iteration; keep that run when it reaches a verdict
  /// (docs/sdp-solver.md, "Retry from a larger start").
  bool retry_from_larger_start = true;
  CenteringRule centering = CenteringRule::kAdaptive;
  SchurFactorization schur_factorization = SchurFactorization::kAutomatic;
  ChordalMode chordal = ChordalMode::kAutomatic;
  /// kAutomatic converts a symmetric block of at least this order when the sum of its
  /// cliques' squared orders is at most chordal_max_storage_fraction of its squared order.
  int chordal_min_order = 200;
  double chordal_max_storage_fraction = 0.3;
  /// The dual restoration's Gram matrix G_ij = tr(F_i F_j) (docs/sdp-solver.md, "Method"
  /// 9) is formed dense for m up to this order (it also serves the projected-ray test
  /// there), sparse and factored supernodally above it.
  int dense_gram_max_order = 3000;
  int verbosity = 0;  ///< 0 silent, 1 per-iteration log to stderr
  bool IsValid(std::string* error) const;
};

/// One row of the per-iteration log (the table CSDP prints).
struct IterationLog {
  int iteration = 0;
  double primal_objective = 0.0;      ///< c'x (x: the m free variables)
  double dual_objective = 0.0;        ///< <F_0, Y>
  double relative_gap = 0.0;          ///< |primal - dual| / (1 + |primal| + |dual|)
  double primal_infeasibility = 0.0;  ///< |sum_i x_i F_i - F_0 - X| / (1 + |F_0|)
  double dual_infeasibility = 0.0;    ///< |c - (<F_i, Y>)_i| / (1 + |c|)
  double mu = 0.0;                    ///< <X, Y> / n, n the total block order
  double primal_step = 0.0;           ///< step length taken in (x, X)
  double dual_step = 0.0;             ///< step length taken in Y
  double sigma = 0.0;                 ///< the centring parameter of the corrector
  double seconds = 0.0;               ///< wall time since the solve started
};

struct SolverSummary {
  SolverStatus status = SolverStatus::kNotRun;
  std::string message = "Solve was not called.";
  double primal_objective = 0.0;   ///< c' x
  double dual_objective = 0.0;     ///< tr(F_0 Y)
  /// The six DIMACS error measures (Mittelmann's definitions, docs/sdp-solver.md).
  double dimacs_errors[6] = {0, 0, 0, 0, 0, 0};
  int iterations = 0;
  SchurFactorization schur_factorization_used = SchurFactorization::kDenseCholesky;
  SearchDirection direction = SearchDirection::kHkm;
  int factorization_retries = 0;
  double total_seconds = 0.0;
  double schur_seconds = 0.0;          ///< forming M
  double factorization_seconds = 0.0;  ///< factoring M
  double step_seconds = 0.0;           ///< directions and step lengths
  /// For kPrimalInfeasible / kDualInfeasible: the residual of the ray stored in the
  /// Solution, normalised as documented.
  double certificate_residual = 0.0;
  /// The margin the certificate proves (docs/sdp-solver.md, "Certificate margin"):
  /// for kPrimalInfeasible 1 / tr(Y) with tr(F_0 Y) = 1, i.e. lambda_min(sum F_i x_i - F_0)
  /// <= -certificate_margin for every x; for kDualInfeasible 1 / ||x||_2 with c'x = -1,
  /// i.e. ||c - (tr(F_i Y))_i||_2 >= certificate_margin for every Y >= 0. Also set (to the
  /// rejected candidate's margin) when a certificate was refused at rounding level; else 0.
  double certificate_margin = 0.0;
  /// Final relative measures (docs/sdp-solver.md, "Status tests"):
  /// |c'x - tr(F_0 Y)| / (1 + |c'x| + |tr(F_0 Y)|), ||sum F_i x_i - F_0 - X||_F / (1 + ||F_0||_F),
  /// ||(c_i - tr(F_i Y))_i||_2 / (1 + ||c||_2).
  double relative_gap = 0.0;
  double primal_infeasibility = 0.0;
  double dual_infeasibility = 0.0;
  int num_variables = 0;          ///< m
  int total_dimension = 0;        ///< sum of the block orders
  double schur_density = 1.0;     ///< fraction of structurally non-zero entries of M
  /// Phase 1 (docs/sdp-solver.md, "Infeasibility detection"): whether the main run ended
  /// undecided and the phase-1 problem min t s.t. sum F_i x_i + t I - F_0 >= 0 was solved,
  /// its status (kNotRun when it did not run) and its iterations, which are included in
  /// `iterations` and appended to `log`.
  bool phase_one_ran = false;
  SolverStatus phase_one_status = SolverStatus::kNotRun;
  int phase_one_iterations = 0;
  /// The NT retry (SolverOptions::retry_with_nt): whether it ran, how it ended and its
  /// iterations (included in `iterations`, its rows appended to `log`). When it reached a
  /// verdict, the summary's status, objectives, residuals and `direction` are its own.
  bool nt_retry_ran = false;
  SolverStatus nt_retry_status = SolverStatus::kNotRun;
  int nt_retry_iterations = 0;
  /// The retry from a larger start (SolverOptions::retry_from_larger_start), as the NT
  /// retry's fields.
  bool start_retry_ran = false;
  SolverStatus start_retry_status = SolverStatus::kNotRun;
  int start_retry_iterations = 0;
  std::vector<IterationLog> log;
  /// Sparse path (docs/sdp-solver.md): whether blocks were split into cliques, how many
  /// cliques, the largest clique, the overlap variables added, and a one-line description.
  /// The other fields describe the converted problem; x, X and Y are the original's.
  bool chordal_used = false;
  int num_cliques = 0;
  int largest_clique = 0;
  int overlap_variables = 0;
  std::string sparse_path = "dense: blocks as given";

  bool IsSolved() const { return status == SolverStatus::kSolved; }
  std::string BriefReport() const;
  std::string FullReport() const;
  /// Every field but the log, under the keys of `rampart sdp --json` (docs/sdp-solver.md,
  /// "Command line"): total_seconds is "solve_seconds", the enums are their ToString
  /// names, certificate_residual is present only when IsInfeasible(status).
  nlohmann::json ToJson() const;
};

/// Solution of the primal (x, X) and dual (Y) problems. For kPrimalInfeasible Y is
/// the certificate (Y >= 0, tr(F_i Y) = 0, tr(F_0 Y) > 0, scaled to tr(F_0 Y) = 1);
/// for kDualInfeasible x is the ray (sum F_i x_i >= 0, c'x < 0, scaled to c'x = -1).
struct Solution {
  Eigen::VectorXd x;
  BlockMatrix X;
  BlockMatrix Y;
};

/// Solves `problem`. Never throws on a numerical outcome (that is the status);
/// throws std::invalid_argument when the problem or the options are invalid.
SolverSummary Solve(const Problem& problem, const SolverOptions& options, Solution* solution);

/// An upper estimate of the dense workspace Solve allocates for `problem` [bytes]: 26
/// block-diagonal matrices shaped like the problem's blocks (iterates, directions,
/// factorisations, eigensolvers; phase 1 adds one block of order 2) and, for the Schur
/// complement and the constraint Gram matrix, five m x m matrices. Callers that load a
/// problem from a file compare it with the machine's memory before solving.
double EstimateWorkspaceBytes(const Problem& problem);

}  // namespace rampart::sdp
