// The componentwise bound of the coverage check (componentwise_bound.h; theorem C,
// docs/lmi-derivations.md "Componentwise bound").
#include "componentwise_bound.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "rampart/verify/lipschitz.h"

namespace rampart::verify {

void ComponentwiseTotals::Add(const ComponentwiseTotals& other) {
  claim_steps += other.claim_steps;
  congested_claim_steps += other.congested_claim_steps;
  violations += other.violations;
  worst_ratio = std::max(worst_ratio, other.worst_ratio);
  bound_sum += other.bound_sum;
  claim_bound_sum += other.claim_bound_sum;
  claim_error_sum += other.claim_error_sum;
  level_steps.resize(std::max(level_steps.size(), other.level_steps.size()), 0);
  for (size_t l = 0; l < other.level_steps.size(); ++l) level_steps[l] += other.level_steps[l];
}

FreeFlowComponentwise ComponentwiseInFreeFlow(const model::Scenario& scenario, const model::GainFile& gains) {
  const model::ActmModel model(scenario.network);
  model::StepInputs inputs;
  inputs.u = Eigen::VectorXd::Zero(model.num_inputs());  // u moves branch constants only
  inputs.beta = scenario.split_ratio;
  inputs.xi = scenario.xi;
  Eigen::MatrixXd g = FreeFlowJacobian(model, inputs) - gains.L * gains.C;
  g.diagonal().array() += 1.0;
  g = g.cwiseAbs();
  FreeFlowComponentwise out;
  out.row_sum_max = g.rowwise().sum().maxCoeff();
  out.spectral_radius = Eigen::EigenSolver<Eigen::MatrixXd>(g, false).eigenvalues().cwiseAbs().maxCoeff();
  return out;
}

namespace detail {

ComponentwiseBound::ComponentwiseBound(int n, int window)
    : window_(window), b_(Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity())) {
  box_.name = "the box spanned by x and xhat";
}

void ComponentwiseBound::Score(int k, const Eigen::VectorXd& e, const Eigen::VectorXd& a,
                               bool congested, double level, ComponentwiseTotals* t,
                               CoverageTrace* trace) {
  b_ = b_.cwiseMin(a);
  if (count_ == 0) block_start_ = b_;
  const double m = b_.maxCoeff();
  bool violated = false;
  for (int i = 0; i < e.size(); ++i) {
    const double allowed = b_[i] + kRoundingShare * a[i];
    const double ratio = allowed > 0.0 ? std::abs(e[i]) / allowed : 0.0;
    t->worst_ratio = std::max(t->worst_ratio, ratio);
    violated = violated || std::abs(e[i]) > (1.0 + 1e-9) * allowed;
  }
  // An estimate that overflowed (a diverging observer) is bounded by nothing: counted as a
  // violation rather than left out of the checks, and it makes no claim.
  const bool finite = e.allFinite() && std::isfinite(m);
  if (violated || !finite) ++t->violations;
  if (!finite) {
    if (trace) trace->componentwise_bound[k] = std::numeric_limits<double>::quiet_NaN();
    return;
  }
  t->bound_sum += 1e3 * m;
  for (size_t l = 0; l < t->level_steps.size(); ++l)
    if (1e3 * m <= CoverageSummary::kReportLevels[l]) ++t->level_steps[l];
  if (m <= level) {
    ++t->claim_steps;
    if (congested) ++t->congested_claim_steps;
    t->claim_bound_sum += 1e3 * m;
    t->claim_error_sum += 1e3 * e.cwiseAbs().maxCoeff();
  }
  if (trace) trace->componentwise_bound[k] = 1e3 * m;
}

void ComponentwiseBound::Update(const model::ActmModel& model, const model::MinGraph& graph,
                                const Eigen::Ref<const Eigen::VectorXd>& x,
                                const Eigen::VectorXd& xhat, const Eigen::MatrixXd& gain,
                                const Eigen::MatrixXd& C, const Eigen::VectorXd& w1,
                                const Eigen::VectorXd& w2) {
  const int n = static_cast<int>(b_.size());
  box_.lower = x.cwiseMin(xhat);
  box_.upper = x.cwiseMax(xhat);
  const model::JacobianEnclosure enc = model.EncloseJacobian(box_, graph);
  // The box contains x, so some branch of every node is active on it; an empty enclosure
  // would be a bug of the enclosure, not a state of traffic.
  if (enc.region_empty) throw std::logic_error("componentwise bound: empty enclosure on the box of x and xhat");
  // F = x + (T / l) flows whatever the model's A (f = F - A x carries I - A into J_f and into
  // the enclosure), so I + J_f - L C would count I - A twice: subtract it with L C.
  lc_.noalias() = gain * C;
  if (graph.linear_part.size() != 0) lc_ += graph.linear_part;
  next_ = w1.cwiseAbs();
  next_.noalias() += gain.cwiseAbs() * w2.cwiseAbs();
  for (int i = 0; i < n; ++i) next_[i] += RowBound(graph, enc, i);
  // The window's bound (theorem C, "over a window"): every `window` steps, the product of
  // the steps' interval matrices carries b from the window's first step.
  if (window_ > 0) {
    const int window = window_;
    if (static_cast<int>(ac_.size()) < window) { ac_.resize(window); ar_.resize(window); d_.resize(window); }
    Eigen::MatrixXd& c = ac_[count_];
    c = 0.5 * (enc.lower + enc.upper) - lc_;
    c.diagonal().array() += 1.0;
    ar_[count_] = 0.5 * (enc.upper - enc.lower);
    d_[count_] = w1.cwiseAbs();
    d_[count_].noalias() += gain.cwiseAbs() * w2.cwiseAbs();
    if (++count_ == window) {
      Eigen::MatrixXd pc = Eigen::MatrixXd::Identity(n, n), pr = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(n);
      for (int j = window - 1; j >= 0; --j) {
        sum.noalias() += (pc.cwiseAbs() + pr) * d_[j];
        // (pc +- pr)(ac +- ar) in midpoint-radius form (an enclosure of every product).
        // The rounding of the product pc ac: at most gamma |pc| |ac| entrywise, gamma = (n + 2) eps.
        const double gamma = (n + 2) * std::numeric_limits<double>::epsilon();
        Eigen::MatrixXd nr = pc.cwiseAbs() * (ar_[j] + gamma * ac_[j].cwiseAbs()) + pr * (ac_[j].cwiseAbs() + ar_[j]);
        Eigen::MatrixXd nc = pc * ac_[j];
        pc.swap(nc);
        pr.swap(nr);
      }
      const Eigen::VectorXd multi = (pc.cwiseAbs() + pr) * block_start_ + sum;
      next_ = next_.cwiseMin(multi);
      count_ = 0;
    }
  }
  b_.swap(next_);
}

double ComponentwiseBound::RowBound(const model::MinGraph& graph,
                                    const model::JacobianEnclosure& enc, int i) {
  const int n = static_cast<int>(b_.size());
  // The nodes row i reads, with every node their branches read (a node's index is above
  // those it reads, so one sweep down from the largest index closes the set).
  const int num_nodes = graph.NumNodes();
  in_cone_.assign(num_nodes, 0);
  for (int j = 0; j < num_nodes; ++j) in_cone_[j] = graph.output(i, j) != 0.0;
  for (int j = num_nodes - 1; j >= 0; --j) {
    if (!in_cone_[j]) continue;
    for (size_t br = 0; br < graph.nodes[j].branches.size(); ++br)
      if (enc.possibly_active[j][br])
        for (const auto& [k, c] : graph.nodes[j].branches[br].node_coeffs) in_cone_[k] = 1;
  }
  cone_.clear();
  int64_t combinations = 1;
  for (int j = 0; j < num_nodes; ++j) {
    if (!in_cone_[j]) continue;
    cone_.push_back(j);
    int active = 0;
    for (bool a : enc.possibly_active[j]) active += a ? 1 : 0;
    combinations *= std::max(active, 1);
    if (combinations > kMaxRowCombinations) return HullRow(enc, i);
  }
  // Odometer over the possibly active branches of the cone's nodes.
  choice_.assign(cone_.size(), 0);
  for (size_t c = 0; c < cone_.size(); ++c) choice_[c] = NextActive(enc, cone_[c], -1);
  grad_.resize(n, num_nodes);
  double best = 0.0;
  for (;;) {
    row_.setZero(n);
    for (size_t c = 0; c < cone_.size(); ++c) {
      const int j = cone_[c];
      auto gj = grad_.col(j);
      gj.setZero();
      if (choice_[c] < 0) continue;  // no branch possibly active: the node cannot occur
      const model::Branch& br = graph.nodes[j].branches[choice_[c]];
      for (const auto& [k, coeff] : br.x_coeffs) gj[k] += coeff;
      for (const auto& [k, coeff] : br.node_coeffs) gj += coeff * grad_.col(k);
      if (graph.output(i, j) != 0.0) row_ += graph.scale * graph.output(i, j) * gj;
    }
    if (graph.linear_part.size() != 0) row_ += graph.linear_part.row(i).transpose();
    row_[i] += 1.0;  // F = x + flows; lc_ takes the linear part I - A back out
    double sum = 0.0;
    for (int j = 0; j < n; ++j) sum += std::abs(row_[j] - lc_(i, j)) * b_[j];
    best = std::max(best, sum);
    size_t c = 0;
    for (; c < cone_.size(); ++c) {
      const int next = NextActive(enc, cone_[c], choice_[c]);
      if (next >= 0) {
        choice_[c] = next;
        break;
      }
      choice_[c] = NextActive(enc, cone_[c], -1);
    }
    if (c == cone_.size()) break;
  }
  return best;
}

int ComponentwiseBound::NextActive(const model::JacobianEnclosure& enc, int node, int after) {
  const std::vector<bool>& a = enc.possibly_active[node];
  for (int b = after + 1; b < static_cast<int>(a.size()); ++b)
    if (a[b]) return b;
  return -1;
}

double ComponentwiseBound::HullRow(const model::JacobianEnclosure& enc, int i) const {
  double sum = 0.0;
  for (int j = 0; j < b_.size(); ++j) {
    const double delta = i == j ? 1.0 : 0.0;
    sum += std::max(std::abs(delta + enc.lower(i, j) - lc_(i, j)),
                    std::abs(delta + enc.upper(i, j) - lc_(i, j))) *
           b_[j];
  }
  return sum;
}

}  // namespace detail
}  // namespace rampart::verify
