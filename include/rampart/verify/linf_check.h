// Randomized L-infinity verification of an observer certificate
// (docs/verification.md, "Randomized L-infinity runs"; docs/paper-notes.md section 2).
//
// The true model and the observer run side by side:
//   x[k+1]    = F(x[k], u[k]) + B_w w[k]
//   y[k]      = C x[k] + D_w w[k]
//   xhat[k+1] = F(xhat[k], u[k]) + L (y[k] - C xhat[k])
// and at every step the certificate's bound is checked,
//   |z[k]| = |Z e[k]| <= zeta[k] = sqrt( mu1 (1 - alpha)^k e[0]' P e[0] + mu^2 W[k]^2 ),
// with e = x - xhat, mu^2 = mu0 mu1 + mu2 and W[k] = max_{j <= k} |w[j]|_2.
//
// Region accounting: the certificate only speaks about trajectories that stay in
// its region (both x and xhat, ActmModel::InRegion at the step's inputs). A step is
// *covered* when every step from 0 to k was in the region; violations at covered
// steps are the ones that refute the certificate. Steps after a run first left the
// region are counted apart (their worst ratio and violations are reported, not hidden).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/gain_file.h"
#include "rampart/model/actm.h"
#include "rampart/model/profiles.h"

namespace rampart::verify {

/// The bound of a certificate, from a gain file's numbers.
struct LinfBound {
  double alpha = 0.0;
  double mu1 = 0.0;
  double mu_squared = 0.0;  ///< mu0 mu1 + mu2
  Eigen::MatrixXd P;        ///< n x n
  Eigen::MatrixXd Z;        ///< nz x n

  static LinfBound FromGains(const model::GainFile& gains);
  /// zeta[k] for V(e[0]) = e[0]' P e[0] = v0 and W[k] = w_sup.
  double Evaluate(int k, double v0, double w_sup) const;
};

enum class DisturbanceKind {
  kRandom,    ///< w[k] uniform in the ball |w|_2 <= W (direction and radius random)
  kBangBang,  ///< w[k] = W s / sqrt(q), s a sign vector held for random durations
};
std::string ToString(DisturbanceKind kind);

/// How the inputs u[k] of a run are drawn.
enum class InputMode {
  /// Piecewise-constant levels, each input held for a random number of steps:
  /// demands uniform in [0, demand_max_fraction cap], exit capacities uniform in
  /// [exit_capacity_min_fraction cap, cap].
  kUniform,
  /// The scenario's seeded profile generator (model/profiles.h), reseeded per run:
  /// inputs of the same kind as the scenario's (its congestion episodes included).
  kGenerator,
};
std::string ToString(InputMode mode);

/// The observer that is run. The certificate's recursion V(e[k+1]) <= (1 - alpha) V(e[k])
/// + alpha mu0 |w[k]|^2 is about the unprojected update xi = F(xhat) + L (y - C xhat);
/// projecting xi onto a box B in the P-norm (PNormBoxProjector) can only shrink
/// V(x[k+1] - xhat[k+1]) when x[k+1] is in B, so the bound still holds at every covered
/// step as long as B contains the region (docs/verification.md, "The projected observer").
enum class ObserverProjection {
  kNone,         ///< the paper's observer: xhat[k+1] = xi
  kPhysicalBox,  ///< xhat[k+1] = the P-norm projection of xi onto [0, rho_m]^n
  kRegionBox,    ///< xhat[k+1] = the P-norm projection of xi onto the region's box
};
std::string ToString(ObserverProjection projection);

struct VerifyOptions {
  int runs = 200;
  /// Index of the first run: the runs are first_run .. first_run + runs - 1, each with
  /// RunSeed(seed, index), so shards of one campaign (rampart sweep) reproduce it exactly.
  int first_run = 0;
  int steps = 3000;                   ///< steps per run, k = 0 .. steps
  uint64_t seed = 1;
  /// W [veh/m]: |w[k]|_2 <= W. Default: the paper's |w|_Linf = 2.875e-3.
  double disturbance_bound = 2.875e-3;
  /// Share of runs with bang-bang disturbances (the others random).
  double bang_bang_share = 0.5;
  int threads = 0;                    ///< 0: std::thread::hardware_concurrency()
  /// A violation is |z[k]| > (1 + ratio_tolerance) zeta[k] (rounding of the check itself).
  double ratio_tolerance = 1e-9;
  InputMode input_mode = InputMode::kUniform;
  /// kGenerator: the generator (run r uses seed RunSeed(seed, r) for its profile).
  model::ProfileGeneratorSpec generator;
  /// kUniform: piecewise constant, each held for a uniform number of steps in
  /// [hold_min_steps, hold_max_steps]. Demands (f_in, on-ramp demands) are uniform
  /// in [0, demand_max_fraction * capacity]; exit capacities (f_out, off-ramp
  /// outflow limits) uniform in [exit_capacity_min_fraction * capacity, capacity].
  int hold_min_steps = 50;
  int hold_max_steps = 500;
  double demand_max_fraction = 1.0;
  double exit_capacity_min_fraction = 0.0;
  /// Keep the true state physical: x[k+1] = clamp(F(x[k]) + B_w w[k], 0, rho_m). Since
  /// F maps the box into itself, the clamp is the same as applying a disturbance w'
  /// with |w'_i| <= |w_i| (the applied change), and w' is what the bound uses. Only
  /// when B_w = [I, *] and D_w = [0, *] (the default layout), otherwise ignored.
  bool project_true_state = true;
  /// The observer run against the model (see ObserverProjection).
  ObserverProjection observer_projection = ObserverProjection::kNone;
  /// Runs whose traces (x, xhat, |z|, zeta per step) are kept in the summary.
  std::vector<int> trace_runs;
  bool IsValid(std::string* error) const;
};

/// Per-step record of a traced run.
struct RunTrace {
  Eigen::MatrixXd x, xhat;       ///< n x (steps + 1)
  Eigen::VectorXd z_norm, zeta;  ///< size steps + 1
  std::vector<char> covered;     ///< size steps + 1
  /// Switched certificates: max_i sqrt(B[k] (P^-1)_ii), max_i |e_i[k]| [veh/m] and the
  /// class that gave B[k+1] (-1: none applied), size steps + 1.
  Eigen::VectorXd cell_bound, cell_error;
  std::vector<int> regime_class;
};

struct RunResult {
  int run = 0;                       ///< 0-based run index (first_run + position)
  uint64_t seed = 0;                 ///< the run's own seed, derived from (seed, run)
  DisturbanceKind disturbance = DisturbanceKind::kRandom;
  double worst_ratio = 0.0;          ///< max |z| / zeta over covered steps
  int worst_step = -1;
  int violations = 0;                ///< covered steps with a violation
  int covered_steps = 0;
  int uncovered_steps = 0;           ///< steps at or after the first exit from the region
  int first_exit_step = -1;          ///< -1 when the run never left the region
  bool true_state_left = false;      ///< at the first exit the true state x was out (else only xhat)
  int uncovered_in_region_steps = 0; ///< uncovered steps back inside the region
  double uncovered_worst_ratio = 0.0;
  int uncovered_violations = 0;
  double initial_v = 0.0;            ///< e[0]' P e[0]
  double final_error_norm = 0.0;     ///< |e[steps]|_2
  int projected_steps = 0;           ///< steps whose estimate the projection changed
  /// Projections with x[k+1] in the box that increased V(x[k+1] - xhat[k+1]) by more
  /// than 1e-9 relative (the property the certificate needs; expected 0).
  int projection_expansions = 0;
  /// Switched certificates (docs/verification.md, "Switched certificates"): steps at which
  /// each class gave the bound's update, and over covered steps the sums of
  /// max_i sqrt(B[k] (P^-1)_ii) (the per-cell bound) and of max_i |e_i[k]| [veh/m].
  std::vector<int64_t> class_steps;
  double cell_bound_sum = 0.0, cell_bound_max = 0.0, cell_error_sum = 0.0;
};

struct VerifySummary {
  std::string gains_formulation;
  std::string region_name;
  VerifyOptions options;
  int threads_used = 0;
  double mu = 0.0, alpha = 0.0;
  // Totals in run order (the deterministic reduction).
  double worst_ratio = 0.0;          ///< over covered steps of all runs
  int worst_run = -1, worst_step = -1;
  int64_t violations = 0;            ///< covered violations: refute the certificate
  int runs_with_violation = 0;
  int64_t covered_steps = 0, uncovered_steps = 0;
  int runs_left_region = 0;
  int runs_true_state_left = 0;      ///< runs whose first exit was the true state's
  double uncovered_worst_ratio = 0.0;
  int64_t uncovered_violations = 0;
  int64_t projected_steps = 0, projection_expansions = 0;
  double seconds = 0.0;
  /// Switched certificates: totals of RunResult's class_steps and cell sums.
  std::vector<int64_t> class_steps;
  double cell_bound_sum = 0.0, cell_bound_max = 0.0, cell_error_sum = 0.0;
  std::vector<RunResult> runs;
  std::vector<RunTrace> traces;      ///< one per options.trace_runs entry, same order
  std::string message = "RunVerification was not called.";

  bool true_state_projected = false;  ///< project_true_state was applicable and used
  [[nodiscard]] bool has_violation() const { return violations > 0; }
  /// Adds the totals of a shard whose runs all come after this summary's (rampart
  /// sweep): the merge in shard order gives the totals of one unsharded run, worst run
  /// included. `runs` (per-run records) and traces are not merged; options.runs grows.
  void AddShardTotals(const VerifySummary& shard);
  /// Sets `message` from the totals (violated / nothing tested / no violation).
  void SetVerdictMessage();
  double ShareOfRunsLeavingRegion() const;
  double ShareOfUncoveredSteps() const;
  std::string BriefReport() const;
  std::string FullReport() const;
  /// The verify report (docs/file-formats.md, "verify report"). Timing fields are
  /// left out when include_timing is false, so reports can be compared byte for byte.
  std::string ToJson(bool include_timing = true) const;
};

/// Per-run seed: SplitMix64 of (seed, run), independent of the thread count.
uint64_t RunSeed(uint64_t seed, int run);

/// Runs the randomized verification of `gains` on `model` (beta and xi from
/// `nominal`, its u ignored). Initial states and estimates are drawn uniformly in
/// the gain file's region (rejection sampling with InRegion). Throws
/// std::invalid_argument when options or dimensions are wrong.
VerifySummary RunVerification(const model::ActmModel& model, const model::GainFile& gains,
                              const model::StepInputs& nominal, const VerifyOptions& options);

}  // namespace rampart::verify
