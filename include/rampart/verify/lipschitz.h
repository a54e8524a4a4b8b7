// Lipschitz constants of the ACTM nonlinearity on an operating region
// (docs/verification.md, "Lipschitz constants"; seed paper Definition 1).
//
// For the model's nonlinearity f(x, u) = F(x, u) - A x (the paper's A = I; a
// model built with another A, ActmModel(network, A), subtracts the linear part
// A - I from the paper's f), the Lipschitz constant on a region X is
//   gamma* = sup_{x != y in X, u in U} |f(x, u) - f(y, u)|_2 / |x - y|_2.
// This file brackets it:
//  - lower bounds, every one the difference quotient of an actual pair (x, y) of
//    region states: random pairs, sampled Jacobians |J(x)|_2 confirmed by a
//    pair along the top right singular vector, and NLopt local searches that
//    maximise the quotient and |J|_2 from the best samples;
//  - a certified upper bound from the model's entry-wise Jacobian enclosure,
//    || max(|J_lo|, |J_hi|) ||_2, valid on the region's box (the mean-value
//    argument needs the segment between x and y inside the enclosed set).
// An assumed gamma below the lower bound is unsound; between the bounds it is
// unproven; at or above the upper bound it is certified.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"

namespace rampart::verify {

enum class LipschitzVerdict {
  kNotChecked,  ///< no gamma given
  kUnsound,     ///< gamma < lower bound: a pair of region states violates it
  kUnproven,    ///< lower bound <= gamma < upper bound
  kCertified,   ///< gamma >= certified upper bound
};
std::string ToString(LipschitzVerdict verdict);

struct LipschitzOptions {
  int samples = 20000;              ///< random pairs, and as many random Jacobian points
  uint64_t seed = 1;
  int local_starts = 8;             ///< local searches of each kind
  int local_max_evaluations = 4000; ///< per local search
  /// NLopt derivative-free algorithm name for the quotient search ("LN_SBPLX",
  /// "LN_NELDERMEAD", ...); the |J|_2 search always uses LN_NELDERMEAD.
  std::string local_algorithm = "LN_SBPLX";
  /// Rejection sampling gives up on a sample after this many draws outside the region.
  int max_draws_per_sample = 10000;
  bool IsValid(int num_states, std::string* error) const;
};

struct LipschitzSummary {
  std::string region_name;
  std::string linear_part_name = "identity";  ///< what A is ("identity", "regime", "gains")
  int num_states = 0;
  double pair_lower_bound = 0.0;          ///< best random pair
  double jacobian_lower_bound = 0.0;      ///< best confirmed sampled Jacobian
  double jacobian_sampled_max = 0.0;      ///< best sampled |J|_2 (before confirmation)
  double local_search_lower_bound = 0.0;  ///< best NLopt result (confirmed by a pair)
  double lower_bound = 0.0;               ///< max of the three: a real pair's quotient
  Eigen::VectorXd witness_x, witness_y;   ///< the pair attaining lower_bound
  Eigen::VectorXd witness_u;              ///< the inputs of that pair
  /// The branches active at witness_x that are not free-flow ("o_3: capacity", ...).
  std::vector<std::string> witness_regime;
  /// Certified (from the model's Jacobian enclosure) for the inputs enclosed: the
  /// hull over u = 0, u = u_max and the random input draws (`enclosures` of them).
  double upper_bound = 0.0;
  int enclosures = 0;
  int64_t accepted_samples = 0, rejected_draws = 0, function_evaluations = 0;
  double seconds = 0.0;
  std::string message = "EstimateLipschitz was not called.";

  LipschitzVerdict Verdict(double gamma) const;
  std::string BriefReport() const;
  /// The report with the verdict on gamma (gamma < 0: no verdict).
  std::string FullReport(double gamma = -1.0) const;
  /// JSON object (nlohmann-compatible text).
  std::string ToJson(double gamma = -1.0) const;
};

/// Brackets the Lipschitz constant of the model's f on `region` for inputs u
/// uniform in [0, capacity]^m (beta and xi from `nominal`, whose u is ignored).
/// Deterministic for a given seed. Throws std::invalid_argument on bad options.
LipschitzSummary EstimateLipschitz(const model::ActmModel& model, const model::Region& region,
                                   const model::StepInputs& nominal, const LipschitzOptions& options);

/// The Jacobian of the model's f with every min node on its free-flow branch
/// (constant in x), n x n. For the paper's A = I, A_regime = I + FreeFlowJacobian is
/// the linear part of the uncongested regime.
Eigen::MatrixXd FreeFlowJacobian(const model::ActmModel& model, const model::StepInputs& nominal);

/// u_max, size m: the capacity bounding each input (f_in: section 1, f_out:
/// section N, ramps: one lane), in veh/s.
Eigen::VectorXd InputUpperBounds(const model::ActmModel& model);

/// Fast membership test with a prebuilt graph, equal to ActmModel::InRegion(region,
/// x, inputs) when `graph` = BuildMinGraph(inputs); `values` and `regime` are
/// workspaces (no allocation once sized). The region must have been checked once.
bool InRegionWithGraph(const model::Region& region, const model::MinGraph& graph,
                       const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* values,
                       model::Regime* regime);

}  // namespace rampart::verify
