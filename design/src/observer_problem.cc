// Theorem 1's data from the model: the observer problem, its sparsity and the
// multiplier structure (include/rampart/design/design.h, docs/lmi-derivations.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <Eigen/SparseCore>
#include <fmt/format.h>

#include "rampart/design/design.h"
#include "design_detail.h"
#include "rampart/model/input_error.h"

namespace rampart::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

using detail::kInf;

/// |J|_2 for the sampled lower bound on the Lipschitz constant. Up to 200 states exactly
/// (SVD); above, a Rayleigh quotient sqrt(v' J'J v), |v| = 1, after 60 power iterations on
/// the sparse J (never above |J|_2, so still a lower bound, and linear in n per sample
/// where the SVD is cubic).
double SpectralNorm(const MatrixXd& m) {
  if (m.rows() <= 200) {
    Eigen::JacobiSVD<MatrixXd> svd(m);
    return svd.singularValues()(0);
  }
  const Eigen::SparseMatrix<double> s = m.sparseView();
  VectorXd v = VectorXd::Ones(m.cols()).normalized();
  double quotient = 0.0;
  for (int it = 0; it < 60; ++it) {
    const VectorXd w = s.transpose() * (s * v);
    quotient = std::max(quotient, v.dot(w));
    const double norm = w.norm();
    if (!(norm > 0.0)) break;
    v = w / norm;
  }
  return std::sqrt(std::max(0.0, quotient));
}

using detail::Allowed;
/// The model with the design's A (f = F - A x); A = I keeps the paper's model.
model::ActmModel WithStateMatrix(const model::ActmModel& m, const MatrixXd& A) {
  if (A.isIdentity(0.0)) return model::ActmModel(m.network());
  return model::ActmModel(m.network(), A);
}
}  // namespace

bool ProblemOptions::IsValid(std::string* error) const {
  if (!(z_scale > 0.0) || !std::isfinite(z_scale)) {
    if (error) *error = "z_scale must be a positive number";
    return false;
  }
  if (!std::isfinite(gamma)) {
    if (error) *error = "gamma must be finite (negative: compute it)";
    return false;
  }
  if (lipschitz_samples < 0) {
    if (error) *error = "lipschitz_samples must be >= 0";
    return false;
  }
  if (p_bandwidth_cells < -1 || gain_radius_cells < -1) {
    if (error) *error = "p_bandwidth_cells and gain_radius_cells must be >= 0 (-1: dense)";
    return false;
  }
  return true;
}

std::vector<int> StateCells(const model::Network& net) {
  std::vector<int> cell(net.NumStates());
  for (int i = 0; i < net.num_sections; ++i) cell[i] = i;
  for (int k = 0; k < net.NumOnRamps(); ++k) cell[net.OnRampStateIndex(k)] = net.on_ramp_sections[k];
  for (int k = 0; k < net.NumOffRamps(); ++k) cell[net.OffRampStateIndex(k)] = net.off_ramp_sections[k];
  return cell;
}

Sparsity MakeSparsity(const std::vector<int>& cell, const MatrixXd& C, int p_bandwidth_cells,
                      int gain_radius_cells) {
  // docs/lmi-derivations.md, "Structured formulations".
  Sparsity s;
  const int n = static_cast<int>(cell.size());
  if (p_bandwidth_cells >= 0)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i <= j; ++i)
        if (std::abs(cell[i] - cell[j]) <= p_bandwidth_cells) s.p_upper.emplace_back(i, j);
  if (gain_radius_cells >= 0) {
    s.dilated = true;
    for (int k = 0; k < C.rows(); ++k) {
      int measured = -1;
      for (int j = 0; j < n; ++j)
        if (C(k, j) != 0.0) measured = j;
      for (int a = 0; a < n; ++a)
        if (measured >= 0 && std::abs(cell[a] - cell[measured]) <= gain_radius_cells) s.gain_entries.emplace_back(a, k);
    }
  }
  return s;
}

MatrixXd SensorMatrix(int n, const std::vector<int>& measured) {
  MatrixXd C = MatrixXd::Zero(static_cast<int>(measured.size()), n);
  for (size_t r = 0; r < measured.size(); ++r) {
    if (measured[r] < 0 || measured[r] >= n)
      throw InputError("sensors", fmt::format("sensor {}", r + 1), fmt::format("a state in 1..{}", n),
                       std::to_string(measured[r] + 1));
    C(static_cast<int>(r), measured[r]) = 1.0;
  }
  return C;
}
MultiplierStructure BuildMultiplierStructure(const model::ActmModel& model,
                                             const model::StepInputs& inputs,
                                             const model::Region& region) {
  // docs/lmi-derivations.md, "multiplier": every k-branch min becomes a chain of
  // 2-branch mins; each node's increment is a linear form over xi = [e; dv_free].
  const model::MinGraph g = model.BuildMinGraph(inputs);
  const int n = model.num_states();
  int max_free = 0;
  for (const model::MinNode& node : g.nodes) max_free += std::max<int>(0, node.branches.size() - 1);
  const int width = n + max_free;
  std::vector<VectorXd> h(g.NumNodes());
  std::vector<VectorXd> rows_a, rows_b;
  std::vector<std::string> names;
  int free = 0;
  for (int j = 0; j < g.NumNodes(); ++j) {
    const model::MinNode& node = g.nodes[j];
    std::vector<int> branches;
    for (int b = 0; b < static_cast<int>(node.branches.size()); ++b)
      if (std::isfinite(node.branches[b].constant) && Allowed(region, j, b)) branches.push_back(b);
    if (branches.empty())
      throw InputError("region '" + region.name + "'", "allowed", "at least one branch", "none for " + node.name);
    auto linear = [&](int b) {
      VectorXd row = VectorXd::Zero(width);
      const model::Branch& br = node.branches[b];
      for (const auto& [k, c] : br.x_coeffs) row(k) += c;
      for (const auto& [k, c] : br.node_coeffs) row += c * h[k];
      return row;
    };
    VectorXd current = linear(branches[0]);
    std::string current_desc = node.branches[branches[0]].description;
    for (size_t t = 1; t < branches.size(); ++t) {
      const VectorXd other = linear(branches[t]);
      const double scale = std::max(current.cwiseAbs().maxCoeff(), other.cwiseAbs().maxCoeff());
      if ((current - other).cwiseAbs().maxCoeff() <= 1e-14 * std::max(scale, 1e-300)) {
        continue;  // equal increments: the minimum's increment is that one, exactly
      }
      VectorXd unit = VectorXd::Zero(width);
      unit(n + free) = 1.0;
      rows_a.push_back(unit - current);
      rows_b.push_back(unit - other);
      names.push_back(fmt::format("{}: min({}, {})", node.name, current_desc,
                                  node.branches[branches[t]].description));
      current = unit;
      current_desc = fmt::format("dv_{}", free + 1);
      ++free;
    }
    h[j] = current;
  }
  MatrixXd H(g.NumNodes(), n + free);
  for (int j = 0; j < g.NumNodes(); ++j) H.row(j) = h[j].head(n + free).transpose();
  // f = (T/l) output v + linear_part x  =>  Delta f = (T/l) output H xi + linear_part e.
  const MatrixXd d_eff = g.scale * g.output * H;
  MultiplierStructure s;
  s.a_eff = model.StateMatrix() + d_eff.leftCols(n);
  if (g.linear_part.size() > 0) s.a_eff += g.linear_part;
  s.d_free = d_eff.rightCols(free);
  s.branch_a.resize(free, n + free);
  s.branch_b.resize(free, n + free);
  for (int k = 0; k < free; ++k) {
    s.branch_a.row(k) = rows_a[k].head(n + free).transpose();
    s.branch_b.row(k) = rows_b[k].head(n + free).transpose();
  }
  s.names = std::move(names);
  return s;
}

ObserverProblem MakeObserverProblem(const model::ActmModel& model_in, const model::StepInputs& inputs,
                                    const MatrixXd& C, const model::Region& region,
                                    const ProblemOptions& options, ProblemInfo* info) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("design options", "", error);
  const int n = model_in.num_states();
  const int p = static_cast<int>(C.rows());
  if (C.cols() != n || p == 0) throw InputError("sensors", "C", fmt::format("a p x {} matrix, p >= 1", n),
                                                fmt::format("{} x {}", C.rows(), C.cols()));
  ProblemInfo local;
  ProblemInfo& pi = info ? *info : local;
  ObserverProblem d;
  const std::string& src = options.a.source;
  if (options.a.matrix.size() > 0) {
    if (options.a.matrix.rows() != n || options.a.matrix.cols() != n || !options.a.matrix.allFinite())
      throw InputError(src, "A", fmt::format("a finite {} x {} matrix", n, n),
                       fmt::format("{} x {}", options.a.matrix.rows(), options.a.matrix.cols()));
    d.A = options.a.matrix;
  } else if (src == "identity") {
    d.A = MatrixXd::Identity(n, n);
  } else if (src.rfind("regime:", 0) == 0) {
    const std::string name = src.substr(7);
    if (name != "uncongested")
      throw InputError("--A", "", "identity, regime:uncongested or a matrix file", src);
    const model::ActmModel base(model_in.network());
    const model::MinGraph g = base.BuildMinGraph(inputs);
    model::Regime regime;
    for (const model::MinNode& node : g.nodes) regime.active.push_back(node.free_flow_branch);
    d.A = MatrixXd::Identity(n, n) + base.Affine(regime, inputs).jacobian;
  } else {
    // The design reads no files (DesignRequest): the caller reads a matrix file once, at the edge.
    throw InputError(src, "A", "the matrix read by the caller into ProblemOptions::a.matrix",
                     "only the file's name");
  }
  pi.a_source = src;
  d.C = C;
  if (options.weights.present()) {
    if (options.weights.model_error_std.size() != n || options.weights.sensor_error_std.size() != p)
      throw InputError("noise weights", "model_error_std/sensor_error_std",
                       fmt::format("{} and {} entries (the design's states and sensors)", n, p),
                       fmt::format("{} and {}", options.weights.model_error_std.size(),
                                   options.weights.sensor_error_std.size()));
    options.weights.DisturbanceMatrices(&d.Bw, &d.Dw);
  } else {
    d.Bw = MatrixXd::Zero(n, n + p);
    d.Bw.leftCols(n).setIdentity();
    d.Dw = MatrixXd::Zero(p, n + p);
    d.Dw.rightCols(p).setIdentity();
  }
  d.Z = options.z_scale * MatrixXd::Identity(n, n);

  // Lipschitz constant of f - (A - I) x on the region: certified upper bound from the
  // enclosure, sampled lower bound from Jacobians at states of the region.
  const model::ActmModel m = WithStateMatrix(model_in, d.A);
  model::JacobianEnclosure enc = m.EncloseJacobian(region, inputs);
  // The envelope over time-varying split ratios and xi: the entry-wise hull of the
  // enclosures bounds every step's Jacobian, so its norm bound covers the whole profile.
  for (const model::StepInputs& other : options.envelope) {
    const model::JacobianEnclosure e = m.EncloseJacobian(region, other);
    if (e.region_empty) continue;
    if (enc.region_empty) {
      enc = e;
      continue;
    }
    enc.lower = enc.lower.cwiseMin(e.lower);
    enc.upper = enc.upper.cwiseMax(e.upper);
  }
  pi.gamma_upper_bound = enc.SpectralNormUpperBound();
  std::mt19937 rng(options.seed);
  double lower = 0.0;
  int inside = 0;
  VectorXd x(n);
  const model::MinGraph graph = m.BuildMinGraph(inputs);
  for (int s = 0; s < options.lipschitz_samples; ++s) {
    for (int k = 0; k < n; ++k) {
      std::uniform_real_distribution<double> u(region.lower(k), region.upper(k));
      x(k) = u(rng);
    }
    if (!m.InRegion(region, x, graph)) continue;
    ++inside;
    lower = std::max(lower, SpectralNorm(m.Jacobian(x, inputs)));
  }
  pi.gamma_lower_bound = lower;
  pi.lower_bound_samples_in_region = inside;
  if (options.gamma < 0.0) {
    d.gamma = pi.gamma_upper_bound;
    pi.gamma_certified = true;
  } else {
    d.gamma = options.gamma;
    pi.gamma_certified = options.gamma >= pi.gamma_upper_bound;
    if (options.gamma < lower)
      pi.warnings.push_back(fmt::format(
          "unsound assumption: the given gamma = {:.4g} is below a sampled lower bound {:.4g} on the "
          "Lipschitz constant of f - (A - I) x on region '{}' (|J(x)|_2 at a state of the region); the "
          "certificate holds only for a model with that smaller Lipschitz constant",
          options.gamma, lower, region.name));
    else if (!pi.gamma_certified)
      pi.warnings.push_back(fmt::format(
          "gamma = {:.4g} is not certified: the certified upper bound on region '{}' is {:.4g} (sampled "
          "lower bound {:.4g})",
          options.gamma, region.name, pi.gamma_upper_bound, lower));
  }
  d.structure = BuildMultiplierStructure(m, inputs, region);
  d.sparsity = MakeSparsity(StateCells(model_in.network()), C, options.p_bandwidth_cells, options.gain_radius_cells);
  return d;
}
}  // namespace rampart::design
