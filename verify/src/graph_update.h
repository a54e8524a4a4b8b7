// Internal: fast refresh of a min graph's input-dependent constants.
//
// ActmModel::BuildMinGraph costs about 90 us for n = 30, too much per step of a
// randomized run. Only the constants of input-limited branches depend on u, and
// linearly (u_k, or u_k / (1 - beta) for fixed beta and xi). The map is identified
// once from m + 1 builds and checked against a fresh build at a random u; when the
// check fails, the updater rebuilds the graph instead (always correct, only slower).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"

namespace rampart::verify::internal {

class InputGraphUpdater {
 public:
  /// `nominal` fixes beta and xi; its u is ignored.
  InputGraphUpdater(const model::ActmModel& model, const model::StepInputs& nominal);
  /// A graph equal to model.BuildMinGraph(inputs) (inputs with the nominal beta, xi).
  model::MinGraph Build(const model::StepInputs& inputs) const;
  /// Updates `graph` (from Build or BuildMinGraph with the same beta, xi) to `u`.
  /// No allocation on the fast path.
  void Update(const model::StepInputs& inputs, model::MinGraph* graph) const;
  bool linear() const { return linear_; }

 private:
  struct Term {
    int node, branch;
    double constant;                                  // at u = 0
    std::vector<std::pair<int, double>> coefficients;  // d constant / d u_k
  };
  const model::ActmModel* model_;
  model::MinGraph base_;
  std::vector<Term> terms_;
  bool linear_ = false;
};

}  // namespace rampart::verify::internal
