// The componentwise bound of one run of the coverage check (theorem C,
// docs/lmi-derivations.md "Componentwise bound"): b_i >= |e_i| for every state, carried
// from step to step through the regimes that the box of x and xhat allows. Internal to
// rampart::verify (verify/src/coverage_check.cc).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "rampart/model/actm.h"
#include "rampart/verify/coverage_check.h"

namespace rampart::verify::detail {

class ComponentwiseBound {
 public:
  /// `window` > 0: also the bound over windows of that many steps (0: one step only).
  ComponentwiseBound(int n, int window);
  /// Step k: the reset b = min(b, a) (a_i >= |e_i| from [0, rho_m]), then the checks: a
  /// violation when some |e_i| exceeds b_i beyond rounding, the claim at `level` [veh/m].
  void Score(int k, const Eigen::VectorXd& e, const Eigen::VectorXd& a, bool congested,
             double level, ComponentwiseTotals* t, CoverageTrace* trace);
  /// b[k+1] = G[k] b[k] + |w1| + |L| |w2| with the true model's graph at step k (the one w1
  /// is measured against). Row i of G[k] b[k] is the largest over the regimes that can occur
  /// on the box of x and xhat of sum_j |(I + J_r - L C)_ij| b_j: the branches possibly active
  /// on the box (the enclosure), combined over the nodes that row i reads. A row whose
  /// combinations exceed kMaxRowCombinations uses the entrywise enclosure instead (larger).
  void Update(const model::ActmModel& model, const model::MinGraph& graph,
              const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::VectorXd& xhat,
              const Eigen::MatrixXd& gain, const Eigen::MatrixXd& C, const Eigen::VectorXd& w1,
              const Eigen::VectorXd& w2);

 private:
  static constexpr int64_t kMaxRowCombinations = 4096;
  /// |e_i| <= b_i up to rounding: e and b are different sums of the same numbers, so where
  /// both are near 0 they differ by a few ulps of the densities; 1e-12 of the box bound a_i
  /// (below 1e-9 veh/km) covers it.
  static constexpr double kRoundingShare = 1e-12;

  /// max over the row's regimes of sum_j |delta_ij + J_ij - (L C)_ij| b_j.
  double RowBound(const model::MinGraph& graph, const model::JacobianEnclosure& enc, int i);
  /// The next branch of `node` after `after` that can be active on the box, or -1.
  static int NextActive(const model::JacobianEnclosure& enc, int node, int after);
  /// Row i with the entrywise enclosure: sum_j max(|I + Jlo - LC|, |I + Jhi - LC|)_ij b_j.
  double HullRow(const model::JacobianEnclosure& enc, int i) const;

  int window_ = 0;
  Eigen::VectorXd b_, next_, row_;
  model::Region box_;
  Eigen::MatrixXd lc_, grad_;
  std::vector<char> in_cone_;
  std::vector<int> cone_, choice_;
  // The current window: its steps so far, b at its first step, and per step the interval
  // matrix I + J - L C (midpoint ac_, radius ar_) and the disturbance term |w1| + |L| |w2|.
  int count_ = 0;
  Eigen::VectorXd block_start_;
  std::vector<Eigen::MatrixXd> ac_, ar_;
  std::vector<Eigen::VectorXd> d_;
};

}  // namespace rampart::verify::detail
