// States drawn inside a certificate's region (verify/src/region_sampler.h,
// docs/verification.md "Initial states in the region").
#include "region_sampler.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "rampart/verify/lipschitz.h"

namespace rampart::verify::detail {
namespace {

constexpr int kUniformDraws = 200;
constexpr int kAnchorScales = 40;  // anchors lower + 2^-j (target - lower), j = 0..40
constexpr int kRayDraws = 1000;

// The coordinates the region pins to the anchor's value: moving coordinate k alone by any
// fraction 2^-j of its box width (j = 0..40, either way) leaves the region. An on-ramp with
// merge share xi_j = 0 gives one: its merge node min(v_f rhohat_j, xi_j (...), (xi_j / w_c) C)
// is on the free-flow branch only where rhohat_j = 0 (the others are 0 and win ties above it),
// so a region allowing that branch alone lies in the face rhohat_j = lower of its box.
std::vector<char> CoordinatesPinnedAt(const model::Region& region, const Eigen::VectorXd& anchor,
                                      const std::function<bool(const Eigen::VectorXd&)>& inside) {
  const int n = static_cast<int>(anchor.size());
  std::vector<char> pinned(n, 1);
  Eigen::VectorXd probe = anchor;
  for (int k = 0; k < n; ++k) {
    const double width = region.upper[k] - region.lower[k];
    for (int j = 0; j <= kAnchorScales && pinned[k]; ++j)
      for (const double sign : {1.0, -1.0}) {
        probe[k] = anchor[k] + sign * std::ldexp(width, -j);
        if (probe[k] >= region.lower[k] && probe[k] <= region.upper[k] && inside(probe)) {
          pinned[k] = 0;
          break;
        }
      }
    probe[k] = anchor[k];
  }
  return pinned;
}

// Monotonicity of an affine expression in x given the signs of the nodes it reads:
// +1 nondecreasing, -1 nonincreasing, 0 constant, 2 neither (or unknown).
int CombineSigns(int a, int b) {
  if (a == 0) return b;
  if (b == 0) return a;
  return a == b ? a : 2;
}

int TermSign(double coefficient, int sign) {
  if (coefficient == 0.0 || sign == 0) return 0;
  if (sign == 2) return 2;
  return coefficient > 0.0 ? sign : -sign;
}

int BranchSign(const model::Branch& b, const std::vector<int>& node_sign) {
  int s = 0;
  for (const auto& [k, c] : b.x_coeffs) s = CombineSigns(s, TermSign(c, 1));
  for (const auto& [m, c] : b.node_coeffs) s = CombineSigns(s, TermSign(c, node_sign[m]));
  return s;
}

}  // namespace

bool DrawStateInRegion(const model::Region& region, const model::MinGraph& graph,
                       model::Random& rng, Eigen::VectorXd* z, Eigen::VectorXd* values,
                       model::Regime* regime) {
  const int n = static_cast<int>(z->size());
  const std::function<bool(const Eigen::VectorXd&)> inside = [&](const Eigen::VectorXd& v) {
    return InRegionWithGraph(region, graph, v, values, regime);
  };
  auto uniform_in_box = [&](Eigen::VectorXd* v) {
    for (int k = 0; k < n; ++k)
      (*v)[k] = region.lower[k] + (region.upper[k] - region.lower[k]) * rng.Uniform();
  };
  // Uniform rejection sampling first: exact for boxes and large regions.
  for (int attempt = 0; attempt < kUniformDraws; ++attempt) {
    uniform_in_box(z);
    if (inside(*z)) return true;
  }
  // Small regions (a regime is a thin polyhedron in the box: the uncongested region of
  // the paper's network holds about 1e-5 of its box): a point on a random ray from an
  // anchor inside the region, at a uniform fraction of the ray's extent in the region
  // (found by bisection; exact for convex regions, and every draw is checked).
  Eigen::VectorXd anchor(n), target(n), probe(n);
  bool found = false;
  for (int j = 0; j <= kAnchorScales && !found; ++j) {
    uniform_in_box(&target);
    anchor = region.lower + std::ldexp(1.0, -j) * (target - region.lower);
    found = inside(anchor);
  }
  // A region with no interior (a face of its box): its lower corner as the anchor, the rays
  // in the face (the pinned coordinates kept at the corner's values).
  std::vector<char> pinned;
  if (!found) {
    anchor = region.lower;
    if (!inside(anchor)) return false;
    pinned = CoordinatesPinnedAt(region, anchor, inside);
  }
  for (int attempt = 0; attempt < kRayDraws; ++attempt) {
    uniform_in_box(&target);
    for (size_t k = 0; k < pinned.size(); ++k)
      if (pinned[k]) target[k] = anchor[k];
    double lo = 0.0, hi = 1.0;
    probe = target;
    if (!inside(probe)) {
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        probe = anchor + mid * (target - anchor);
        (inside(probe) ? lo : hi) = mid;
      }
      hi = lo;
    }
    *z = anchor + (hi * rng.Uniform()) * (target - anchor);
    if (inside(*z)) return true;
  }
  return false;
}

bool RegionIsDownSet(const model::Region& region, const model::MinGraph& graph) {
  // By induction over the nodes in topological order: below a state of the region every node
  // is still on its free-flow branch, whose value is not larger there while the other
  // branches' values are not smaller (ties go to the lowest index, the free-flow branch 0).
  if (static_cast<int>(region.allowed.size()) != graph.NumNodes()) return false;
  std::vector<int> node_sign(graph.NumNodes(), 2);
  for (int j = 0; j < graph.NumNodes(); ++j) {
    const model::MinNode& node = graph.nodes[j];
    const int f = node.free_flow_branch;
    if (f != 0) return false;
    for (int b = 0; b < static_cast<int>(node.branches.size()); ++b)
      if (region.allowed[j][b] != (b == f)) return false;
    node_sign[j] = BranchSign(node.branches[f], node_sign);
    if (node_sign[j] == -1 || node_sign[j] == 2) return false;
    for (int b = 0; b < static_cast<int>(node.branches.size()); ++b) {
      if (b == f || std::isinf(node.branches[b].constant))
        continue;  // an omitted branch is never active
      const int s = BranchSign(node.branches[b], node_sign);
      if (s == 1 || s == 2) return false;
    }
  }
  return true;
}

std::string NoStateInRegionMessage(const model::Region& region, const model::MinGraph& graph) {
  const Eigen::VectorXd& corner = region.lower;
  std::string why;
  for (int k = 0; k < corner.size() && why.empty(); ++k)
    if (!(corner[k] <= region.upper[k]))
      why = fmt::format("state {}'s box is empty (lower {} > upper {})", k + 1, corner[k],
                        region.upper[k]);
  if (why.empty() && !region.allowed.empty()) {
    Eigen::VectorXd values;
    model::Regime regime;
    graph.EvaluateNodes(corner, &values, &regime);
    for (int j = 0; j < graph.NumNodes() && why.empty(); ++j) {
      const model::MinNode& node = graph.nodes[j];
      const int b = regime.active[j];
      if (region.allowed[j][b]) continue;
      std::string allowed;
      for (int a = 0; a < static_cast<int>(node.branches.size()); ++a)
        if (region.allowed[j][a])
          allowed +=
              fmt::format("{}'{}'", allowed.empty() ? "" : ", ", node.branches[a].description);
      why = fmt::format(
          "at the box's lower corner node {} is on its branch '{}' (= {:.6g}), which the region "
          "does "
          "not allow (allowed: {})",
          node.name, node.branches[b].description, values[j], allowed.empty() ? "none" : allowed);
    }
  }
  if (why.empty()) why = "its lower corner is in it, yet no draw was";
  if (RegionIsDownSet(region, graph))
    return fmt::format(
        "region '{}' is empty: {}; the region holds every state of its box below one of its "
        "states, "
        "so it holds none",
        region.name, why);
  return fmt::format(
      "no state of region '{}' found ({} uniform draws, {} anchors and the box's lower corner "
      "tried); {}",
      region.name, kUniformDraws, kAnchorScales + 1, why);
}

}  // namespace rampart::verify::detail
