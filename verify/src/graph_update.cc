// Fast refresh of input-dependent branch constants (verify/src/graph_update.h).
#include "graph_update.h"

#include <cmath>

#include "rampart/model/random.h"

namespace rampart::verify::internal {
namespace {

bool SameConstants(const model::MinGraph& a, const model::MinGraph& b) {
  if (a.NumNodes() != b.NumNodes()) return false;
  for (int j = 0; j < a.NumNodes(); ++j) {
    if (a.nodes[j].branches.size() != b.nodes[j].branches.size()) return false;
    for (size_t k = 0; k < a.nodes[j].branches.size(); ++k) {
      const double x = a.nodes[j].branches[k].constant, y = b.nodes[j].branches[k].constant;
      if (std::isinf(x) || std::isinf(y)) {
        if (x != y) return false;
        continue;
      }
      if (std::abs(x - y) > 1e-12 * std::max(1.0, std::abs(y))) return false;
    }
  }
  return true;
}

}  // namespace

InputGraphUpdater::InputGraphUpdater(const model::ActmModel& model, const model::StepInputs& nominal)
    : model_(&model) {
  const int m = model.num_inputs();
  model::StepInputs in = nominal;
  in.u = Eigen::VectorXd::Zero(m);
  base_ = model.BuildMinGraph(in);
  std::vector<model::MinGraph> unit(m);
  for (int k = 0; k < m; ++k) {
    in.u.setZero();
    in.u[k] = 1.0;
    unit[k] = model.BuildMinGraph(in);
  }
  for (int j = 0; j < base_.NumNodes(); ++j)
    for (int b = 0; b < static_cast<int>(base_.nodes[j].branches.size()); ++b) {
      const double c0 = base_.nodes[j].branches[b].constant;
      if (std::isinf(c0)) continue;
      Term t{j, b, c0, {}};
      for (int k = 0; k < m; ++k) {
        const double ck = unit[k].nodes[j].branches[b].constant;
        if (ck != c0) t.coefficients.emplace_back(k, ck - c0);
      }
      if (!t.coefficients.empty()) terms_.push_back(std::move(t));
    }
  // Check the linear map at a random input against a fresh build.
  model::Random rng(12345);
  in.u.resize(m);
  for (int k = 0; k < m; ++k) in.u[k] = rng.Uniform();
  model::MinGraph updated = base_;
  linear_ = true;
  Update(in, &updated);
  linear_ = SameConstants(updated, model.BuildMinGraph(in));
}

model::MinGraph InputGraphUpdater::Build(const model::StepInputs& inputs) const {
  if (!linear_) return model_->BuildMinGraph(inputs);
  model::MinGraph g = base_;
  Update(inputs, &g);
  return g;
}

void InputGraphUpdater::Update(const model::StepInputs& inputs, model::MinGraph* graph) const {
  if (!linear_) {
    *graph = model_->BuildMinGraph(inputs);
    return;
  }
  for (const Term& t : terms_) {
    double c = t.constant;
    for (const auto& [k, a] : t.coefficients) c += a * inputs.u[k];
    graph->nodes[t.node].branches[t.branch].constant = c;
  }
}

}  // namespace rampart::verify::internal
