// The ACTM's min graph, regimes and their Jacobians (include/rampart/model/actm.h,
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

// One branch of a min node.
Branch MinGraphBranch(BranchKind kind, double constant, std::vector<std::pair<int, double>> xc,
                      std::vector<std::pair<int, double>> nc, std::string desc) {
  Branch b;
  b.kind = kind;
  b.constant = constant;
  b.x_coeffs = std::move(xc);
  b.node_coeffs = std::move(nc);
  b.description = std::move(desc);
  return b;
}

Branch OmittedMinGraphBranch(BranchKind kind, std::string why) {
  return MinGraphBranch(kind, kInf, {}, {}, "omitted (" + why + ")");
}

int AddMinGraphNode(MinGraph* g, MinNode node) {
  g->nodes.push_back(std::move(node));
  return g->NumNodes() - 1;
}

// sigma_i as node coefficients: S_i - r_i.
std::vector<std::pair<int, double>> MinGraphSigmaCoeffs(const MinGraph& g,
                                                        const std::vector<int>& on_of_section,
                                                        int i, double factor) {
  std::vector<std::pair<int, double>> nc = {{g.section_supply[i], factor}};
  const int j = on_of_section[i];
  if (j >= 0) nc.push_back({g.on_ramp_merge[j], -factor});
  return nc;
}

// The description of section i's capacity branch: "v_f rho_c = ..." (lane-scaled, the
// paper's) or "C_i = ..." (a capacity per cell, Network::capacities).
std::string CapacityDescription(bool per_cell, int i, double capacity) {
  return per_cell ? fmt::format("C_{} = {}", i + 1, Num(capacity))
                  : fmt::format("v_f rho_c = {}", Num(capacity));
}

// The section outflow nodes o_i (BuildMinGraph), after the supply and merge nodes they refer to.
void AddMinGraphSectionOutflows(int nsec, const std::vector<double>& capacity, bool per_cell,
                                const std::vector<int>& on_of_section,
                                const std::vector<int>& off_of_section, double vf,
                                const StepInputs& inputs, MinGraph* g) {
  // o_i = min(v_f rho_i, v_f rho_c, Scheck_i / beta_i, sigma_{i+1} / (1 - beta_i)).
  g->section_outflow.resize(nsec);
  for (int i = 0; i < nsec; ++i) {
    const int l = off_of_section[i];
    const double b = l >= 0 ? inputs.beta[l] : 0.0;
    MinNode node;
    node.name = fmt::format("o_{} (outflow of section {})", i + 1, i + 1);
    node.branches.push_back(MinGraphBranch(BranchKind::kFreeFlowDemand, 0.0, {{i, vf}}, {},
                                           fmt::format("v_f rho_{}", i + 1)));
    node.branches.push_back(MinGraphBranch(BranchKind::kCapacity, capacity[i], {}, {},
                                           CapacityDescription(per_cell, i, capacity[i])));
    if (l >= 0) {
      if (b > 0.0)
        node.branches.push_back(MinGraphBranch(BranchKind::kDownstreamSupply, 0.0, {},
                                               {{g->off_ramp_supply[l], 1.0 / b}},
                                               fmt::format("Scheck_{} / beta_{}", l + 1, l + 1)));
      else
        node.branches.push_back(OmittedMinGraphBranch(BranchKind::kDownstreamSupply, "beta = 0"));
    }
    const double inv = 1.0 / (1.0 - b);
    const bool exits_all = l >= 0 && b >= 1.0;
    if (exits_all) {
      node.branches.push_back(OmittedMinGraphBranch(
          i + 1 < nsec ? BranchKind::kDownstreamSupply : BranchKind::kInput, "beta = 1"));
    } else if (i + 1 < nsec) {
      std::string desc = on_of_section[i + 1] >= 0
                             ? fmt::format("S_{} - r_{}", i + 2, on_of_section[i + 1] + 1)
                             : fmt::format("S_{}", i + 2);
      if (l >= 0) desc = "(" + desc + fmt::format(") / (1 - beta_{})", l + 1);
      node.branches.push_back(MinGraphBranch(BranchKind::kDownstreamSupply, 0.0, {},
                                             MinGraphSigmaCoeffs(*g, on_of_section, i + 1, inv),
                                             desc));
    } else {
      node.branches.push_back(MinGraphBranch(
          BranchKind::kInput, inputs.u[1] * inv, {}, {},
          l >= 0 ? fmt::format("f_out / (1 - beta_{})", l + 1) : std::string("f_out")));
    }
    g->section_outflow[i] = AddMinGraphNode(g, std::move(node));
  }
}

// The output matrix of BuildMinGraph: f = (T / l) output v, row j scaled by l / l_j.
void FillMinGraphOutput(const Network& net, int nsec, int num_on, int num_off, int n,
                        const std::vector<int>& on_of_section,
                        const std::vector<int>& off_of_section,
                        const std::vector<double>& row_ratio, const StepInputs& inputs,
                        MinGraph* g) {
  auto on_state = [&](int j) { return nsec + j; };
  auto off_state = [&](int l) { return nsec + num_on + l; };
  // f = (T / l) output v.
  g->output = Eigen::MatrixXd::Zero(n, g->NumNodes());
  for (int i = 0; i < nsec; ++i) {
    if (i == 0) {
      g->output(0, g->inflow) += 1.0;
    } else {
      const int lu = off_of_section[i - 1];
      g->output(i, g->section_outflow[i - 1]) += lu >= 0 ? 1.0 - inputs.beta[lu] : 1.0;
    }
    g->output(i, g->section_outflow[i]) -= 1.0;
    const int j = on_of_section[i];
    if (j >= 0) g->output(i, g->on_ramp_merge[j]) += 1.0;
  }
  for (int j = 0; j < num_on; ++j) {
    g->output(on_state(j), g->on_ramp_inflow[j]) += 1.0;
    g->output(on_state(j), g->on_ramp_merge[j]) -= 1.0;
  }
  for (int l = 0; l < num_off; ++l) {
    const int i = net.off_ramp_sections[l];
    g->output(off_state(l), g->section_outflow[i]) += inputs.beta[l];
    g->output(off_state(l), g->off_ramp_outflow[l]) -= 1.0;
  }
  // Per-cell lengths: row j of f is (T / l_j) (...) = (T / l) (l / l_j) (...).
  if (!net.UniformLengths())
    for (int j = 0; j < n; ++j) g->output.row(j) *= row_ratio[j];
}

}  // namespace

// ---------------------------------------------------------------------------
// The min graph

MinGraph ActmModel::BuildMinGraph(const StepInputs& inputs) const {
  ValidateInputs(inputs);
  const Network& net = network_;
  const int nsec = num_sections_;
  const int n = num_states();
  const double vf = net.fd.free_flow_speed;
  const double wc = net.fd.congestion_wave_speed;
  const double ramp_cap = vf * net.fd.critical_density;
  const double ramp_jam = net.fd.jam_density;
  auto on_state = [&](int j) { return nsec + j; };
  auto off_state = [&](int l) { return nsec + num_on_ + l; };

  MinGraph g;
  g.scale = scale_;
  g.linear_part = linear_part_;
  auto add = [&](MinNode node) { return AddMinGraphNode(&g, std::move(node)); };
  const auto branch = MinGraphBranch;

  // S_i = min(C_i, w_c (rho_m - rho_i)), C_i = lanes v_f rho_c unless set per cell.
  const bool per_cell = !net.capacities.empty();
  g.section_supply.resize(nsec);
  for (int i = 0; i < nsec; ++i) {
    MinNode node;
    node.name = fmt::format("S_{} (supply of section {})", i + 1, i + 1);
    node.branches.push_back(branch(BranchKind::kCapacity, capacity_[i], {}, {},
                                   CapacityDescription(per_cell, i, capacity_[i])));
    node.branches.push_back(branch(BranchKind::kCongestedSupply, wc * jam_[i], {{i, -wc}}, {},
                                   fmt::format("w_c (rho_m - rho_{})", i + 1)));
    g.section_supply[i] = add(std::move(node));
  }
  // r_j = min(v_f rhohat_j, xi (rho_m - rho_i), (xi / w_c) v_f rho_c).
  g.on_ramp_merge.resize(num_on_);
  for (int j = 0; j < num_on_; ++j) {
    const int i = net.on_ramp_sections[j];
    const double xij = inputs.xi[j];
    MinNode node;
    node.name = fmt::format("r_{} (merge of on-ramp {} into section {})", j + 1, j + 1, i + 1);
    node.branches.push_back(branch(BranchKind::kFreeFlowDemand, 0.0, {{on_state(j), vf}}, {},
                                   fmt::format("v_f rhohat_{}", j + 1)));
    node.branches.push_back(branch(BranchKind::kMergeShare, xij * jam_[i], {{i, -xij}}, {},
                                   fmt::format("xi_{} (rho_m - rho_{})", j + 1, i + 1)));
    node.branches.push_back(branch(BranchKind::kMergeCap, xij / wc * capacity_[i], {}, {},
                                   per_cell ? fmt::format("(xi_{} / w_c) C_{}", j + 1, i + 1)
                                            : fmt::format("(xi_{} / w_c) v_f rho_c", j + 1)));
    g.on_ramp_merge[j] = add(std::move(node));
  }
  // Scheck_l = min(v_f rho_c, w_c (rho_m - rhocheck_l)).
  g.off_ramp_supply.resize(num_off_);
  for (int l = 0; l < num_off_; ++l) {
    MinNode node;
    node.name = fmt::format("Scheck_{} (supply of off-ramp {})", l + 1, l + 1);
    node.branches.push_back(branch(BranchKind::kCapacity, ramp_cap, {}, {}, "v_f rho_c"));
    node.branches.push_back(branch(BranchKind::kCongestedSupply, wc * ramp_jam,
                                   {{off_state(l), -wc}}, {},
                                   fmt::format("w_c (rho_m - rhocheck_{})", l + 1)));
    g.off_ramp_supply[l] = add(std::move(node));
  }
  // q_0 = min(f_in, sigma_1).
  {
    MinNode node;
    node.name = "q_0 (inflow into section 1)";
    node.branches.push_back(branch(BranchKind::kInput, inputs.u[0], {}, {}, std::string("f_in")));
    node.branches.push_back(branch(BranchKind::kDownstreamSupply, 0.0, {}, MinGraphSigmaCoeffs(g, on_of_section_, 0, 1.0),
                                   on_of_section_[0] >= 0 ? "S_1 - r_1" : "S_1"));
    g.inflow = add(std::move(node));
  }
  AddMinGraphSectionOutflows(nsec, capacity_, per_cell, on_of_section_, off_of_section_, vf, inputs,
                             &g);
  // rhat_j = min(fhat_j, v_f rho_c, w_c (rho_m - rhohat_j)).
  g.on_ramp_inflow.resize(num_on_);
  for (int j = 0; j < num_on_; ++j) {
    MinNode node;
    node.name = fmt::format("rhat_{} (inflow into on-ramp {})", j + 1, j + 1);
    node.branches.push_back(
        branch(BranchKind::kInput, inputs.u[2 + j], {}, {}, fmt::format("fhat_{}", j + 1)));
    node.branches.push_back(branch(BranchKind::kCapacity, ramp_cap, {}, {}, "v_f rho_c"));
    node.branches.push_back(branch(BranchKind::kCongestedSupply, wc * ramp_jam,
                                   {{on_state(j), -wc}}, {},
                                   fmt::format("w_c (rho_m - rhohat_{})", j + 1)));
    g.on_ramp_inflow[j] = add(std::move(node));
  }
  // scheck_l = min(v_f rhocheck_l, v_f rho_c, fcheck_l).
  g.off_ramp_outflow.resize(num_off_);
  for (int l = 0; l < num_off_; ++l) {
    const double fc = inputs.u[2 + num_on_ + l];
    MinNode node;
    node.name = fmt::format("scheck_{} (outflow of off-ramp {})", l + 1, l + 1);
    node.branches.push_back(branch(BranchKind::kFreeFlowDemand, 0.0, {{off_state(l), vf}}, {},
                                   fmt::format("v_f rhocheck_{}", l + 1)));
    node.branches.push_back(branch(BranchKind::kCapacity, ramp_cap, {}, {}, "v_f rho_c"));
    node.branches.push_back(
        branch(BranchKind::kInput, fc, {}, {}, fmt::format("fcheck_{}", l + 1)));
    g.off_ramp_outflow[l] = add(std::move(node));
  }

  FillMinGraphOutput(network_, nsec, num_on_, num_off_, n, on_of_section_, off_of_section_,
                     row_ratio_, inputs, &g);
  for (int k = 0; k < g.NumNodes(); ++k) g.nodes[k].free_flow_branch = 0;
  return g;
}

// Refreshes what depends on the inputs, in the same layout as BuildMinGraph.
void ActmModel::UpdateMinGraph(const StepInputs& inputs, MinGraph* g) const {
  ValidateInputs(inputs);
  const int nsec = num_sections_;
  if (g->NumNodes() != 2 * nsec + 2 * num_on_ + 2 * num_off_ + 1 ||
      static_cast<int>(g->section_outflow.size()) != nsec || g->output.rows() != num_states())
    throw InputError("min graph", "graph", "a graph built by BuildMinGraph for this network",
                     "a graph of another shape");
  const double wc = network_.fd.congestion_wave_speed;
  for (int j = 0; j < num_on_; ++j) {
    const int i = network_.on_ramp_sections[j];
    const double xij = inputs.xi[j];
    MinNode& node = g->nodes[g->on_ramp_merge[j]];
    node.branches[1].constant = xij * jam_[i];
    node.branches[1].x_coeffs[0].second = -xij;
    node.branches[2].constant = xij / wc * capacity_[i];
  }
  g->nodes[g->inflow].branches[0].constant = inputs.u[0];
  for (int i = 0; i < nsec; ++i) {
    const int l = off_of_section_[i];
    const double b = l >= 0 ? inputs.beta[l] : 0.0;
    MinNode& node = g->nodes[g->section_outflow[i]];
    if (l >= 0) {
      Branch& ramp = node.branches[2];
      const bool was_omitted = ramp.constant == kInf;
      if (b > 0.0) {
        ramp.constant = 0.0;
        ramp.node_coeffs.assign(1, {g->off_ramp_supply[l], 1.0 / b});
        if (was_omitted) ramp.description = fmt::format("Scheck_{} / beta_{}", l + 1, l + 1);
      } else {
        ramp.constant = kInf;
        ramp.node_coeffs.clear();
        if (!was_omitted) ramp.description = "omitted (beta = 0)";
      }
    }
    Branch& down = node.branches.back();
    const double inv = 1.0 / (1.0 - b);
    const bool down_was_omitted = down.constant == kInf;
    if (l >= 0 && b >= 1.0) {
      down.constant = kInf;
      down.node_coeffs.clear();
      if (!down_was_omitted) down.description = "omitted (beta = 1)";
    } else if (i + 1 < nsec) {
      down.constant = 0.0;
      down.node_coeffs.resize(on_of_section_[i + 1] >= 0 ? 2 : 1);
      down.node_coeffs[0] = {g->section_supply[i + 1], inv};
      if (on_of_section_[i + 1] >= 0)
        down.node_coeffs[1] = {g->on_ramp_merge[on_of_section_[i + 1]], -inv};
      if (down_was_omitted) {
        const std::string base = on_of_section_[i + 1] >= 0
                                     ? fmt::format("S_{} - r_{}", i + 2, on_of_section_[i + 1] + 1)
                                     : fmt::format("S_{}", i + 2);
        down.description = l >= 0 ? "(" + base + fmt::format(") / (1 - beta_{})", l + 1) : base;
      }
    } else {
      down.constant = inputs.u[1] * inv;
      down.node_coeffs.clear();
      if (down_was_omitted)
        down.description = l >= 0 ? fmt::format("f_out / (1 - beta_{})", l + 1) : "f_out";
    }
    if (i + 1 < nsec)
      g->output(i + 1, g->section_outflow[i]) = (l >= 0 ? 1.0 - b : 1.0) * row_ratio_[i + 1];
    if (l >= 0) {
      const int s = network_.OffRampStateIndex(l);
      g->output(s, g->section_outflow[i]) = b * row_ratio_[s];
    }
  }
  for (int j = 0; j < num_on_; ++j)
    g->nodes[g->on_ramp_inflow[j]].branches[0].constant = inputs.u[2 + j];
  for (int l = 0; l < num_off_; ++l)
    g->nodes[g->off_ramp_outflow[l]].branches[2].constant = inputs.u[2 + num_on_ + l];
}

namespace {

double BranchValue(const Branch& b, const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::VectorXd& v) {
  if (b.constant == kInf) return kInf;
  double value = b.constant;
  for (const auto& [k, c] : b.x_coeffs) value += c * x[k];
  for (const auto& [k, c] : b.node_coeffs) value += c * v[k];
  return value;
}

// Affine forms of every node with the regime's branches: v = a + G x.
void NodeAffine(const MinGraph& g, const Regime& regime, int n, Eigen::VectorXd* a,
                Eigen::MatrixXd* gm) {
  const int nn = g.NumNodes();
  if (static_cast<int>(regime.active.size()) != nn)
    throw InputError("regime", "active", fmt::format("{} entries (one per node)", nn),
                     std::to_string(regime.active.size()));
  a->setZero(nn);
  gm->setZero(nn, n);
  for (int j = 0; j < nn; ++j) {
    const int b = regime.active[j];
    const MinNode& node = g.nodes[j];
    if (b < 0 || b >= static_cast<int>(node.branches.size()))
      throw InputError(
          "regime", fmt::format("active[{}]", j + 1),
          fmt::format("a branch index in 0..{} for node {}", node.branches.size() - 1, node.name),
          std::to_string(b));
    const Branch& br = node.branches[b];
    if (br.constant == kInf)
      throw InputError("regime", fmt::format("active[{}]", j + 1), "a branch that is not omitted",
                       br.description + " of " + node.name);
    (*a)[j] = br.constant;
    for (const auto& [k, c] : br.x_coeffs) (*gm)(j, k) += c;
    for (const auto& [k, c] : br.node_coeffs) {
      (*a)[j] += c * (*a)[k];
      gm->row(j) += c * gm->row(k);
    }
  }
}

}  // namespace

void MinGraph::EvaluateNodes(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* values,
                             Regime* active) const {
  const int nn = NumNodes();
  values->resize(nn);
  if (active) active->active.assign(nn, 0);
  for (int j = 0; j < nn; ++j) {
    const MinNode& node = nodes[j];
    double best = kInf;
    int best_b = 0;
    for (int b = 0; b < static_cast<int>(node.branches.size()); ++b) {
      const double value = BranchValue(node.branches[b], x, *values);
      if (value < best) {
        best = value;
        best_b = b;
      }
    }
    (*values)[j] = best;
    if (active) active->active[j] = best_b;
  }
}

Eigen::VectorXd MinGraph::EvaluateF(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  Eigen::VectorXd v;
  EvaluateNodes(x, &v);
  Eigen::VectorXd f = scale * (output * v);
  if (linear_part.size() != 0) f += linear_part * x;
  return f;
}

Eigen::MatrixXd MinGraph::Jacobian(const Regime& regime) const {
  const int n = static_cast<int>(output.rows());
  Eigen::VectorXd a;
  Eigen::MatrixXd gm;
  NodeAffine(*this, regime, n, &a, &gm);
  Eigen::MatrixXd j = scale * (output * gm);
  if (linear_part.size() != 0) j += linear_part;
  return j;
}

RegimeAffine MinGraph::Affine(const Regime& regime) const {
  const int n = static_cast<int>(output.rows());
  Eigen::VectorXd a;
  Eigen::MatrixXd gm;
  NodeAffine(*this, regime, n, &a, &gm);
  RegimeAffine out;
  out.jacobian = scale * (output * gm);
  if (linear_part.size() != 0) out.jacobian += linear_part;
  out.offset = scale * (output * a);
  // Rows: (active branch) - (branch b) <= 0, with node references replaced by the
  // regime's affine forms of the earlier nodes.
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> bounds;
  for (int j = 0; j < NumNodes(); ++j) {
    const MinNode& node = nodes[j];
    for (int b = 0; b < static_cast<int>(node.branches.size()); ++b) {
      if (b == regime.active[j]) continue;
      const Branch& br = node.branches[b];
      if (br.constant == kInf) continue;  // omitted: never smaller
      Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
      double constant = br.constant;
      for (const auto& [k, c] : br.x_coeffs) grad[k] += c;
      for (const auto& [k, c] : br.node_coeffs) {
        constant += c * a[k];
        grad += c * gm.row(k).transpose();
      }
      rows.push_back(gm.row(j).transpose() - grad);
      bounds.push_back(constant - a[j]);
      out.row_node_branch.push_back({j, b});
    }
  }
  out.inequalities.resize(static_cast<int>(rows.size()), n);
  out.bounds.resize(static_cast<int>(rows.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    out.inequalities.row(static_cast<int>(r)) = rows[r].transpose();
    out.bounds[static_cast<int>(r)] = bounds[r];
  }
  return out;
}

Regime ActmModel::ActiveRegime(const Eigen::Ref<const Eigen::VectorXd>& x,
                               const StepInputs& inputs) const {
  const MinGraph g = BuildMinGraph(inputs);
  Eigen::VectorXd v;
  Regime regime;
  g.EvaluateNodes(x, &v, &regime);
  return regime;
}

Eigen::MatrixXd ActmModel::Jacobian(const Eigen::Ref<const Eigen::VectorXd>& x,
                                    const StepInputs& inputs, Regime* active) const {
  const MinGraph g = BuildMinGraph(inputs);
  Eigen::VectorXd v;
  Regime regime;
  g.EvaluateNodes(x, &v, &regime);
  Eigen::MatrixXd j = g.Jacobian(regime);
  if (active) *active = std::move(regime);
  return j;
}

RegimeAffine ActmModel::Affine(const Regime& regime, const StepInputs& inputs) const {
  return BuildMinGraph(inputs).Affine(regime);
}


}  // namespace rampart::model
