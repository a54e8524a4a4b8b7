// Regions of the ACTM and the Jacobian enclosure on a region (include/rampart/model/actm.h,
// docs/model.md).
#include "rampart/model/actm.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "actm_detail.h"
#include "rampart/model/input_error.h"

namespace rampart::model {
namespace {

using actm_detail::kInf;
using actm_detail::Num;

}  // namespace

// ---------------------------------------------------------------------------
// Regions and the Jacobian enclosure

Region ActmModel::FullRegion() const {
  Region r;
  r.name = "full";
  r.lower = Eigen::VectorXd::Zero(num_states());
  r.upper = network_.JamDensities();
  return r;
}

Region ActmModel::UncongestedRegion(const StepInputs& inputs) const {
  const MinGraph g = BuildMinGraph(inputs);
  Region r;
  r.name = "uncongested";
  r.lower = Eigen::VectorXd::Zero(num_states());
  r.upper = network_.CriticalDensities();
  // A section with a per-cell capacity below lanes v_f rho_c leaves free flow at the
  // trapezoid's corner C_i / v_f (docs/model.md, "Capacity per cell").
  const double vf = network_.fd.free_flow_speed;
  if (!network_.capacities.empty())
    for (int i = 0; i < num_sections_; ++i)
      if (capacity_[i] < vf * r.upper[i]) r.upper[i] = capacity_[i] / vf;
  r.allowed.resize(g.NumNodes());
  for (int j = 0; j < g.NumNodes(); ++j) {
    r.allowed[j].assign(g.nodes[j].branches.size(), false);
    r.allowed[j][g.nodes[j].free_flow_branch] = true;
  }
  return r;
}

namespace {

void CheckRegion(const Region& region, const MinGraph& g, int n) {
  const std::string src = "region '" + region.name + "'";
  if (region.lower.size() != n || region.upper.size() != n)
    throw InputError(src, "lower/upper", fmt::format("boxes of size {}", n),
                     fmt::format("{} and {}", region.lower.size(), region.upper.size()));
  for (int k = 0; k < n; ++k)
    if (!(region.lower[k] <= region.upper[k]) || !std::isfinite(region.lower[k]) ||
        !std::isfinite(region.upper[k]))
      throw InputError(src, fmt::format("box[{}]", k + 1), "finite lower <= upper",
                       fmt::format("[{}, {}]", Num(region.lower[k]), Num(region.upper[k])));
  if (!region.allowed.empty()) {
    if (static_cast<int>(region.allowed.size()) != g.NumNodes())
      throw InputError(src, "allowed", fmt::format("{} rows (one per node)", g.NumNodes()),
                       std::to_string(region.allowed.size()));
    for (int j = 0; j < g.NumNodes(); ++j)
      if (region.allowed[j].size() != g.nodes[j].branches.size())
        throw InputError(
            src, fmt::format("allowed[{}]", j + 1),
            fmt::format("{} entries (branches of {})", g.nodes[j].branches.size(), g.nodes[j].name),
            std::to_string(region.allowed[j].size()));
  }
}

struct Interval {
  double lo = 0.0, hi = 0.0;
};
Interval Scale(Interval a, double c) {
  return c >= 0.0 ? Interval{c * a.lo, c * a.hi} : Interval{c * a.hi, c * a.lo};
}
using SparseIntervalVector = std::map<int, Interval>;

}  // namespace

bool ActmModel::InRegion(const Region& region, const Eigen::Ref<const Eigen::VectorXd>& x,
                         const StepInputs& inputs) const {
  return InRegion(region, x, BuildMinGraph(inputs));
}

bool ActmModel::InRegion(const Region& region, const Eigen::Ref<const Eigen::VectorXd>& x, const MinGraph& g) const {
  CheckRegion(region, g, num_states());
  for (int k = 0; k < num_states(); ++k)
    if (x[k] < region.lower[k] || x[k] > region.upper[k]) return false;
  if (region.allowed.empty()) return true;
  Eigen::VectorXd v;
  Regime regime;
  g.EvaluateNodes(x, &v, &regime);
  for (int j = 0; j < g.NumNodes(); ++j)
    if (!region.allowed[j][regime.active[j]]) return false;
  return true;
}

// Interval propagation through the min graph (docs/model.md, "enclosure"): node
// values as intervals over the box; a branch is possibly active when its lower
// bound is <= the smallest upper bound of the other branches and the region allows
// it; a node's gradient lies in the hull of its possibly-active branch gradients.
JacobianEnclosure ActmModel::EncloseJacobian(const Region& region, const StepInputs& inputs) const {
  return EncloseJacobian(region, BuildMinGraph(inputs));
}

JacobianEnclosure ActmModel::EncloseJacobian(const Region& region, const MinGraph& g, bool jacobian_bounds) const {
  const int n = num_states();
  CheckRegion(region, g, n);
  const int nn = g.NumNodes();
  std::vector<Interval> value(nn);
  std::vector<SparseIntervalVector> grad(nn);
  JacobianEnclosure out;
  out.possibly_active.resize(nn);
  for (int j = 0; j < nn; ++j) {
    const MinNode& node = g.nodes[j];
    const int nb = static_cast<int>(node.branches.size());
    std::vector<Interval> bv(nb);
    for (int b = 0; b < nb; ++b) {
      const Branch& br = node.branches[b];
      if (br.constant == kInf) {
        bv[b] = {kInf, kInf};
        continue;
      }
      Interval iv{br.constant, br.constant};
      for (const auto& [k, c] : br.x_coeffs) {
        const Interval t = Scale({region.lower[k], region.upper[k]}, c);
        iv.lo += t.lo;
        iv.hi += t.hi;
      }
      for (const auto& [k, c] : br.node_coeffs) {
        const Interval t = Scale(value[k], c);
        iv.lo += t.lo;
        iv.hi += t.hi;
      }
      bv[b] = iv;
    }
    out.possibly_active[j].assign(nb, false);
    Interval node_value{kInf, kInf};
    for (int b = 0; b < nb; ++b) node_value.hi = std::min(node_value.hi, bv[b].hi);
    bool any = false;
    for (int b = 0; b < nb; ++b) {
      if (bv[b].lo == kInf) continue;
      if (!region.allowed.empty() && !region.allowed[j][b]) continue;
      double others = kInf;
      for (int c = 0; c < nb; ++c)
        if (c != b) others = std::min(others, bv[c].hi);
      // A relative slack of 1e-12 keeps rounding from excluding a branch that can tie.
      const double slack = 1e-12 * std::max(1.0, std::abs(others == kInf ? 0.0 : others));
      if (bv[b].lo <= others + slack) {
        out.possibly_active[j][b] = true;
        any = true;
        node_value.lo = std::min(node_value.lo, bv[b].lo);
      }
    }
    if (!any) {
      out.region_empty = true;
      break;
    }
    value[j] = node_value;
    if (!jacobian_bounds) continue;
    // Gradient hull over the possibly-active branches (a missing entry is 0).
    bool first = true;
    SparseIntervalVector hull;
    for (int b = 0; b < nb; ++b) {
      if (!out.possibly_active[j][b]) continue;
      const Branch& br = node.branches[b];
      SparseIntervalVector gb;
      for (const auto& [k, c] : br.x_coeffs) {
        Interval& e = gb[k];
        e.lo += c;
        e.hi += c;
      }
      for (const auto& [k, c] : br.node_coeffs)
        for (const auto& [idx, iv] : grad[k]) {
          const Interval t = Scale(iv, c);
          Interval& e = gb[idx];
          e.lo += t.lo;
          e.hi += t.hi;
        }
      if (first) {
        hull = std::move(gb);
        first = false;
        continue;
      }
      for (auto& [idx, e] : hull) {
        auto it = gb.find(idx);
        const Interval o = it == gb.end() ? Interval{0.0, 0.0} : it->second;
        e.lo = std::min(e.lo, o.lo);
        e.hi = std::max(e.hi, o.hi);
      }
      for (const auto& [idx, o] : gb)
        if (!hull.count(idx)) hull[idx] = {std::min(0.0, o.lo), std::max(0.0, o.hi)};
    }
    grad[j] = std::move(hull);
  }
  if (!jacobian_bounds) return out;
  out.lower = Eigen::MatrixXd::Zero(n, n);
  out.upper = Eigen::MatrixXd::Zero(n, n);
  if (out.region_empty) return out;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < nn; ++j) {
      const double c = g.scale * g.output(i, j);
      if (c == 0.0) continue;
      for (const auto& [idx, iv] : grad[j]) {
        const Interval t = Scale(iv, c);
        out.lower(i, idx) += t.lo;
        out.upper(i, idx) += t.hi;
      }
    }
  if (g.linear_part.size() != 0) {
    out.lower += g.linear_part;
    out.upper += g.linear_part;
  }
  // Outward rounding: a relative 1e-12 covers the floating-point error of the sums.
  out.lower -= 1e-12 * out.lower.cwiseAbs();
  out.upper += 1e-12 * out.upper.cwiseAbs();
  return out;
}

}  // namespace rampart::model
