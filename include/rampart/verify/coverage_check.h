// Coverage of a certificate under a scenario's estimation protocol (docs/verification.md,
// "Coverage under the estimation protocol"; docs/lmi-derivations.md, "switched", theorem S
// with resets).
//
// The truth, the estimators' inputs and the readings are the protocol's
// (model::SimulateProtocol, one protocol seed per run). The observer is the certificate's,
//   xhat[k+1] = Pi(F(xhat[k], u^[k], beta^[k]) + L (y[k] - C xhat[k])),
// with y[k] each sensor's latest reading (held between readings). Everything that makes
// the run differ from the certificate's model x+ = F(x, u, beta0), y = C x is a
// disturbance computed from the run:
//   d[k] = x[k+1] - F(x[k], u[k], beta0) - (F(xhat[k], u^[k], beta^[k]) - F(xhat[k], u[k], beta0)),
//   v[k] = y[k] - C x[k]
// (beta0, xi0: the gain file's scenario, as in the certificate's branch geometry). The
// certificate's w[k] is the least-norm w with Bw w = d[k], Dw w = v[k] (w = [d; v] for
// Bw = [I 0], Dw = [0 I]; docs/lmi-derivations.md, "The run's disturbance in the
// certificate's w"), and its recursion bounds V(e) = e'P e with that w:
//   B[0] = Bbox[0],  B[k+1] = min(Bbox[k+1], min_{c : x[k], xhat[k] in R_c} (1 - alpha_c) B[k] + beta_c |w[k]|^2),
// where Bbox[k] = sum_ij |P_ij| a_i a_j, a_i = max(xhat_i, rho_m,i - xhat_i) >= |e_i| (the
// truth is in [0, rho_m]), is the bound that needs nothing (a reset). The certificate
// *makes a claim* at step k when its per-cell bound max_i min(sqrt(B[k] (P^-1)_ii), a_i) is
// at most the stated claim level; coverage is the share of such steps. Each step checks
// V(e[k]) <= B[k] (a violation otherwise). A step whose (d, v) no w gives (rank [Bw; Dw] <
// n + p, (d, v) outside its range) has no w: B[k+1] is unbounded (the box bound resets it),
// and the step is counted (out_of_range_steps).
//
// With `componentwise` (the plain observer only), the same runs also carry the
// componentwise bound of docs/lmi-derivations.md, "Componentwise bound" (theorem C):
//   b[0] = a[0],  b[k+1] = min(a[k+1], G[k] b[k] + |d[k]| + |L| |v[k]|),
// with G[k]_ij = max(|I + Jlo - L C|_ij, |I + Jhi - L C|_ij) and [Jlo, Jhi] the entrywise
// enclosure of f's Jacobian over the branches that can be active on the box spanned by x[k]
// and xhat[k] (the regimes the step visited). It bounds every |e_i[k]| by b_i[k]; it makes a
// claim at step k when max_i b_i[k] is at most the claim level.
#pragma once

#include <cstdint>
#include <iterator>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/gain_file.h"
#include "rampart/model/scenario.h"

namespace rampart::verify {

struct CoverageOptions {
  int runs = 200;
  int first_run = 0;
  int steps = 3000;  ///< steps per run (the scenario's profile is generated for this many)
  /// Run r uses the protocol seed RunSeed(seed, r) (verify/linf_check.h).
  uint64_t seed = 1;
  int threads = 1;  ///< 0: std::thread::hardware_concurrency()
  /// The level [veh/km] at or below which the per-cell bound counts as a claim.
  double claim_level_veh_per_km = 20.0;
  /// The estimate projected onto [0, rho_m] in the P-norm (docs/verification.md).
  bool projection = true;
  /// xhat[0] = initial_density_fraction * rho_c (as the estimation study).
  double initial_density_fraction = 0.5;
  /// The seed paper's setting (true inputs, no process disturbance, every sensor every step).
  bool paper_setting = false;
  /// Also evaluate the componentwise bound (theorem C); it holds for the plain observer, so
  /// it needs projection = false.
  bool componentwise = false;
  /// With componentwise: also the bound over windows of this many steps (theorem C, "over a
  /// window"); 0: the one-step recursion only.
  int componentwise_window = 10;
  /// Runs (0-based positions) whose per-step record is kept.
  std::vector<int> trace_runs;
  bool IsValid(std::string* error) const;
};

/// Per-step record of a traced run (veh/km).
struct CoverageTrace {
  Eigen::VectorXd cell_bound;    ///< max_i min(sqrt(B[k] (P^-1)_ii), a_i[k])
  Eigen::VectorXd cell_error;    ///< max_i |e_i[k]|
  Eigen::VectorXd box_bound;     ///< max_i a_i[k]: the per-cell bound that needs nothing
  Eigen::VectorXd w_norm;        ///< |w[k]| [veh/m]
  std::vector<int> congested;    ///< sections whose true density is above critical
  std::vector<int> regime_class; ///< class that gave B[k+1] (1-based), 0: none applied
  std::vector<char> reset;       ///< B[k] is the box bound (a reset)
  Eigen::VectorXd componentwise_bound;  ///< max_i b_i[k] (theorem C); empty unless evaluated
};

/// Totals of the componentwise bound (theorem C) over the checked steps.
struct ComponentwiseTotals {
  int64_t claim_steps = 0;            ///< max_i b_i[k] <= claim level
  int64_t congested_claim_steps = 0;  ///< of them, steps with a section above critical
  int64_t violations = 0;             ///< steps with some |e_i[k]| > b_i[k] (refutes the bound)
  double worst_ratio = 0.0;           ///< max over steps and states of |e_i| / b_i
  double bound_sum = 0.0;             ///< veh/km, sum over steps of max_i b_i[k]
  double claim_bound_sum = 0.0, claim_error_sum = 0.0;  ///< veh/km, over claim steps
  std::vector<int64_t> level_steps;   ///< steps with max_i b_i <= each CoverageSummary::kReportLevels
  void Add(const ComponentwiseTotals& other);
};

struct CoverageSummary {
  std::string gains_formulation, region_name, scenario_name, protocol;
  CoverageOptions options;
  int num_classes = 0;
  std::vector<std::string> class_names;
  std::vector<double> class_alpha;
  std::string disturbance_groups = "single";  ///< the gain file's disturbance groups (docs/lmi-derivations.md)
  int64_t steps = 0;          ///< steps checked (runs x (steps + 1))
  int64_t claim_steps = 0;    ///< per-cell bound <= claim level
  int64_t claim_violations = 0;
  int64_t violations = 0;     ///< V(e[k]) > B[k] at any step (refutes the certificate)
  int64_t reset_steps = 0;    ///< steps at which Bbox was the smaller
  int64_t no_class_steps = 0; ///< steps at which no class contained both states
  /// How the run's process and reading errors (d, v) become the certificate's w (w = [d; v],
  /// or the least-norm w with [Bw; Dw] w = [d; v]), and the steps at which no w gives them
  /// (rank [Bw; Dw] < n + p and (d, v) outside its range): B[k+1] is then not bounded (reset).
  std::string disturbance_map;
  int64_t out_of_range_steps = 0;
  int64_t congested_steps = 0, congested_claim_steps = 0;  ///< some section above critical
  std::vector<int64_t> class_steps;
  double claim_bound_sum = 0.0, claim_error_sum = 0.0;  ///< veh/km, over claim steps
  double claim_bound_max = 0.0;
  double worst_ratio = 0.0;   ///< max V(e) / B over all steps
  double w_norm_max = 0.0, w_norm_sum = 0.0;
  double bound_sum = 0.0, error_sum = 0.0;  ///< veh/km, over all steps: mean per-cell bound and max |e_i|
  /// Steps whose per-cell bound is at most each of kReportLevels [veh/km] (the claim at other levels).
  static constexpr double kReportLevels[] = {5.0, 10.0, 20.0, 40.0, 80.0, 120.0};
  std::vector<int64_t> level_steps = std::vector<int64_t>(std::size(kReportLevels), 0);
  /// Per state i: the sum over steps of min(sqrt(B[k] (P^-1)_ii), a_i[k]) [veh/km], and the
  /// steps at which it is at most the claim level (a claim about that state alone).
  Eigen::VectorXd state_bound_sum;
  std::vector<int64_t> state_claim_steps;
  /// The componentwise bound (theorem C), when options.componentwise.
  ComponentwiseTotals componentwise;
  double seconds = 0.0;
  std::vector<CoverageTrace> traces;  ///< one per options.trace_runs entry

  double coverage() const { return steps > 0 ? static_cast<double>(claim_steps) / steps : 0.0; }
  /// A violation of V(e) <= B or, when evaluated, of |e_i| <= b_i.
  [[nodiscard]] bool has_violation() const { return violations > 0 || componentwise.violations > 0; }
  std::string FullReport() const;
  std::string ToJson() const;
};

/// What a gain says about the componentwise bound (theorem C) in free flow, from the file
/// alone: with every node on its free-flow branch at the scenario's nominal split ratios and
/// xi, G = |I + J_free - L0 C| (L0: the file's gain, which a schedule keeps in free flow).
/// The bound contracts there when spectral_radius < 1; row_sum_max is the largest one-step
/// growth of max_i b_i.
struct FreeFlowComponentwise {
  double spectral_radius = 0.0;
  double row_sum_max = 0.0;
};
FreeFlowComponentwise ComponentwiseInFreeFlow(const model::Scenario& scenario, const model::GainFile& gains);

/// Runs the coverage check of `gains` on `scenario` (its network must be the gain file's).
/// Throws rampart::InputError or std::invalid_argument on bad options or sizes.
CoverageSummary RunCoverageCheck(const model::Scenario& scenario, const model::GainFile& gains,
                                 const CoverageOptions& options);

}  // namespace rampart::verify
