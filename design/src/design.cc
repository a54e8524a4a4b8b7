// Observer design: Theorem 1's data from the model, one certified solve
// (include/rampart/design/design.h, docs/lmi-derivations.md).
#include "rampart/design/design.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <Eigen/SparseCore>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rampart/io/file.h"
#include "rampart/io/json.h"
#include "rampart/model/input_error.h"

namespace rampart::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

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

bool Allowed(const model::Region& region, int node, int branch) {
  return region.allowed.empty() || region.allowed[node].empty() || region.allowed[node][branch];
}

bool ParseKind(const std::string& s, model::BranchKind* kind) {
  using model::BranchKind;
  for (BranchKind k : {BranchKind::kFreeFlowDemand, BranchKind::kCapacity, BranchKind::kCongestedSupply,
                       BranchKind::kDownstreamSupply, BranchKind::kInput, BranchKind::kMergeShare,
                       BranchKind::kMergeCap})
    if (model::ToString(k) == s) {
      *kind = k;
      return true;
    }
  return false;
}

std::string KindList() {
  return "\"free-flow demand\", \"capacity\", \"congested supply\", \"downstream supply\", "
         "\"input\", \"merge share\", \"merge cap\"";
}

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

MatrixXd ReadMatrixFile(const std::string& path, int n) {
  const std::string text = io::ReadFile(path, io::kDefaultMaxFileBytes, "a readable matrix file");
  std::vector<double> values;
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '[') {
    const json j = io::ParseJson(text, path);
    if (!j.is_array() || static_cast<int>(j.size()) != n)
      throw InputError(path, "", fmt::format("{} rows", n), j.is_array() ? std::to_string(j.size()) : "no array");
    for (const json& row : j) {
      if (!row.is_array() || static_cast<int>(row.size()) != n)
        throw InputError(path, "", fmt::format("rows of {} numbers", n), row.dump().substr(0, 40));
      for (const json& v : row) {
        if (!v.is_number()) throw InputError(path, "", "numbers", v.dump());
        values.push_back(v.get<double>());
      }
    }
  } else {
    std::istringstream is(text);
    std::string tok;
    while (is >> tok) {
      try {
        size_t used = 0;
        values.push_back(std::stod(tok, &used));
        if (used != tok.size()) throw std::invalid_argument(tok);
      } catch (...) {
        throw InputError(path, "", "whitespace-separated numbers", "'" + tok + "'");
      }
    }
  }
  if (static_cast<int>(values.size()) != n * n)
    throw InputError(path, "", fmt::format("{} x {} = {} numbers", n, n, n * n), std::to_string(values.size()));
  MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      A(i, j) = values[i * n + j];
      if (!std::isfinite(A(i, j))) throw InputError(path, fmt::format("({}, {})", i + 1, j + 1), "a finite number", "not finite");
    }
  return A;
}

model::Region ReadRegionFile(const std::string& path, const model::ActmModel& model,
                             const model::StepInputs& inputs) {
  const json j = io::ReadJsonFile(path, "a readable region file (JSON)");
  const io::JsonObject top(j, "", path, {"name", "base", "lower", "upper", "allowed_kinds", "nodes"});
  const int n = model.num_states();
  const std::string base = top.StringOr("base", "full");
  if (base != "full" && base != "uncongested")
    throw InputError(path, "base", "\"full\" or \"uncongested\"", base);
  // "uncongested": box [0, rho_c] and every node on its free-flow branch, then widened.
  model::Region r = base == "full" ? model.FullRegion() : model.UncongestedRegion(inputs);
  r.name = top.StringOr("name", path);
  // Every bound lies in [0, rho_m] of its state: densities outside it do not occur.
  const VectorXd jam = model.network().JamDensities();
  auto check = [&](const std::string& field, int state, double value) {
    if (!(value >= 0.0 && value <= jam(state)))
      throw InputError(path, field,
                       fmt::format("a density in [0, rho_m] = [0, {}] veh/m ({})", jam(state),
                                   model.network().StateName(state)),
                       fmt::format("{}", value));
    return value;
  };
  auto bound = [&](const char* field, VectorXd* v) {
    if (!top.Has(field)) return;
    const json& b = j[field];
    if (b.is_number()) {
      const double x = io::JsonNumber(b, path, field);
      for (int k = 0; k < n; ++k) (*v)(k) = check(field, k, x);
    } else if (b.is_array() && static_cast<int>(b.size()) == n) {
      for (int k = 0; k < n; ++k) {
        const std::string f = io::IndexField(field, k);
        (*v)(k) = check(f, k, io::JsonNumber(b[k], path, f));
      }
    } else if (b.is_object()) {
      // {"sections": x, "on_ramps": x, "off_ramps": x}, each a number.
      const io::JsonObject o(b, field, path, {"sections", "on_ramps", "off_ramps"});
      const model::Network& net = model.network();
      auto set = [&](const char* key, int from, int count) {
        if (!o.Has(key)) return;
        const double x = o.Number(key);
        for (int k = from; k < from + count; ++k) (*v)(k) = check(o.Field(key), k, x);
      };
      set("sections", 0, net.num_sections);
      set("on_ramps", net.num_sections, net.NumOnRamps());
      set("off_ramps", net.num_sections + net.NumOnRamps(), net.NumOffRamps());
    } else {
      throw InputError(path, field, fmt::format("a number, an array of {} numbers or an object", n),
                       io::DescribeJson(b));
    }
  };
  bound("lower", &r.lower);
  bound("upper", &r.upper);
  const model::MinGraph g = model.BuildMinGraph(inputs);
  auto parse_kinds = [&](const json& a, const std::string& field) {
    std::vector<model::BranchKind> kinds;
    if (!a.is_array()) throw InputError(path, field, "an array of branch kinds (" + KindList() + ")", a.dump());
    for (const json& k : a) {
      model::BranchKind kind;
      if (!k.is_string() || !ParseKind(k.get<std::string>(), &kind))
        throw InputError(path, field, "branch kinds among " + KindList(), k.dump());
      kinds.push_back(kind);
    }
    return kinds;
  };
  if (r.allowed.empty()) {
    r.allowed.assign(g.NumNodes(), {});
    for (int v = 0; v < g.NumNodes(); ++v) r.allowed[v].assign(g.nodes[v].branches.size(), true);
  }
  auto restrict = [&](int v, const std::vector<model::BranchKind>& kinds) {
    for (size_t b = 0; b < g.nodes[v].branches.size(); ++b)
      r.allowed[v][b] = std::find(kinds.begin(), kinds.end(), g.nodes[v].branches[b].kind) != kinds.end();
  };
  if (j.contains("allowed_kinds")) {
    const auto kinds = parse_kinds(j["allowed_kinds"], "allowed_kinds");
    for (int v = 0; v < g.NumNodes(); ++v) restrict(v, kinds);
  }
  if (j.contains("nodes")) {
    if (!j["nodes"].is_object()) throw InputError(path, "nodes", "an object {node name prefix: [kinds]}", j["nodes"].dump());
    for (const auto& [prefix, kinds_json] : j["nodes"].items()) {
      const auto kinds = parse_kinds(kinds_json, "nodes." + prefix);
      int matched = 0;
      for (int v = 0; v < g.NumNodes(); ++v)
        if (g.nodes[v].name.rfind(prefix, 0) == 0) {
          restrict(v, kinds);
          ++matched;
        }
      if (matched == 0) throw InputError(path, "nodes." + prefix, "a prefix of some node name (e.g. \"o_3 \")", "no match");
    }
  }
  for (int v = 0; v < g.NumNodes(); ++v) {
    bool any = false;
    for (size_t b = 0; b < g.nodes[v].branches.size(); ++b)
      any = any || (r.allowed[v][b] && std::isfinite(g.nodes[v].branches[b].constant));
    if (!any) throw InputError(path, "allowed", "at least one branch per node", "none for " + g.nodes[v].name);
  }
  return r;
}

model::Region MakeRegion(const std::string& spec, const model::ActmModel& model,
                         const model::StepInputs& inputs) {
  model::Region r;
  if (spec == "full") {
    r = model.FullRegion();
  } else if (spec == "uncongested") {
    r = model.UncongestedRegion(inputs);
  } else {
    r = ReadRegionFile(spec, model, inputs);
  }
  // Tighten: a branch that cannot be active anywhere on the box (interval bounds of
  // the model's enclosure) is removed, so the multiplier geometry is that of the region.
  const model::JacobianEnclosure enc = model.EncloseJacobian(r, inputs);
  if (enc.region_empty) throw InputError("region '" + r.name + "'", "", "a nonempty region", "an empty one");
  if (static_cast<int>(enc.possibly_active.size()) == model.BuildMinGraph(inputs).NumNodes())
    r.allowed = enc.possibly_active;
  return r;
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
    d.A = ReadMatrixFile(src, n);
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
  for (int s = 0; s < options.lipschitz_samples; ++s) {
    for (int k = 0; k < n; ++k) {
      std::uniform_real_distribution<double> u(region.lower(k), region.upper(k));
      x(k) = u(rng);
    }
    if (!m.InRegion(region, x, inputs)) continue;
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

std::string ToString(DesignStatus s) {
  switch (s) {
    case DesignStatus::kNotRun: return "NotRun";
    case DesignStatus::kCertified: return "Certified";
    case DesignStatus::kInfeasible: return "Infeasible";
    case DesignStatus::kRecheckFailed: return "RecheckFailed";
    case DesignStatus::kSolverFailed: return "SolverFailed";
  }
  return "Unknown";
}

bool DesignOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  if (!(alpha > 0.0 && alpha < 1.0)) return fail(fmt::format("alpha must be in (0, 1), got {}", alpha));
  if (!(mu1 > 0.0) || !std::isfinite(mu1)) return fail(fmt::format("mu1 must be positive, got {}", mu1));
  if (!(margin_factor >= 1e-9 && margin_factor < 1e-1)) return fail("margin_factor must be in [1e-9, 0.1)");
  if (!(solve_margin_factor >= margin_factor)) return fail("solve_margin_factor must be >= margin_factor");
  return backend.IsValid(error);
}

std::string DesignSummary::BriefReport() const {
  std::string s = fmt::format("{}: {}", ToString(status), message);
  if (status == DesignStatus::kCertified) s += fmt::format(" (mu = {:.6g})", mu);
  return s;
}

std::string DesignSummary::FullReport() const {
  std::string s = BriefReport() + "\n";
  s += fmt::format("  LMI 1 order {}, {} scalar variables, {:.3f} s\n", lmi_size, num_variables, seconds);
  s += "  solver: " + solver.message + fmt::format(" ({} iterations, {:.3f} s)\n", solver.iterations, solver.total_seconds);
  if (status == DesignStatus::kInfeasible) s += "  infeasibility ray: " + ray.Report() + "\n";
  if (!certificate.blocks.empty()) {
    s += fmt::format("  certificate (lambda_max <= -{:.3e} = -{:g} lambda_min(P), lambda_min(P) = {:.3e}): {}\n",
                     certificate.required_margin, certificate.margin_factor, certificate.p_min_eigenvalue,
                     certificate.holds ? "holds" : "FAILS");
    for (const Certificate::Block& b : certificate.blocks)
      s += fmt::format("    {}: lambda_max = {:.6e}\n", b.name, b.max_eigenvalue);
  }
  return s;
}

std::string SolverSummaryJson(const sdp::SolverSummary& s, const std::string& backend) {
  json j = s.ToJson();
  j["backend"] = backend;
  return j.dump();
}

namespace {

/// Fills the gain file's numbers from solved variables (user scaling) and rechecks.
/// `L_given` (dilated structured formulation): L = G^-1 W, computed by the caller with the
/// pattern of W; otherwise L = P^-1 Y.
void FillGains(const ObserverProblem& d, Formulation f, double alpha, const MatrixXd& P_in,
               const MatrixXd& Y_in, double eps, const VectorXd& tau, double mu0, double mu1, double mu2,
               double margin_factor, GainFile* g, const MatrixXd* L_given = nullptr) {
  const MatrixXd P = 0.5 * (P_in + P_in.transpose());
  g->formulation = ToString(f);
  g->P = P;
  g->L = L_given ? *L_given : MatrixXd(P.ldlt().solve(Y_in));
  g->Y = P * g->L;
  g->A = d.A;
  g->C = d.C;
  g->Bw = d.Bw;
  g->Dw = d.Dw;
  g->Z = d.Z;
  g->alpha = alpha;
  g->mu0 = mu0;
  g->mu1 = mu1;
  g->mu2 = mu2;
  g->mu = std::sqrt(mu0 * mu1 + mu2);
  g->mu0_normalised = mu0 * mu1;
  g->gamma = f == Formulation::kMultiplier ? 0.0 : d.gamma;
  g->epsilon = f == Formulation::kMultiplier ? 0.0 : std::max(0.0, eps);
  g->multipliers = f == Formulation::kMultiplier ? VectorXd(tau.cwiseMax(0.0)) : VectorXd();
  if (f == Formulation::kMultiplier) {
    g->a_eff = d.structure.a_eff;
    g->d_free = d.structure.d_free;
    g->branch_a = d.structure.branch_a;
    g->branch_b = d.structure.branch_b;
    g->multiplier_names = d.structure.names;
  }
  g->certificate.margin_factor = margin_factor;
  g->certificate = RecheckCertificate(*g);
}

/// The gain file's numbers from a solution x of the normalised program t, rescaled by
/// `scale` (P = scale P', Y = scale Y', eps, tau likewise, mu0 = scale mu0', mu1 = 1/scale:
/// docs/paper-notes.md section 2, "Scale"), and rechecked at that scale.
GainFile GainsFromNormalised(const ObserverProblem& d, const TheoremOneProgram& t, const CompiledLmiProgram& compiled,
                             const VectorXd& x, double alpha, double margin_factor, double scale) {
  const double eps = t.formulation == Formulation::kMultiplier ? 0.0 : compiled.Value(t.eps, x)(0, 0) * scale;
  VectorXd tau(t.tau.size());
  for (size_t k = 0; k < t.tau.size(); ++k) tau(k) = compiled.Value(t.tau[k], x)(0, 0) * scale;
  const double mu0 = std::max(0.0, compiled.Value(t.mu0_var, x)(0, 0)) * scale;
  const double mu2 = std::max(0.0, compiled.Value(t.mu2, x)(0, 0));  // not rescaled
  GainFile g;
  if (t.dilated) {
    // W = G L with G diagonal: L = G^-1 W keeps the local pattern of W (scale-free).
    const VectorXd gdiag = compiled.Value(t.G, x).diagonal();
    if (!(gdiag.minCoeff() > 0.0)) {
      g.certificate.blocks.push_back({"invalid: the dilation G is not positive", INFINITY});
      return g;
    }
    const MatrixXd L = gdiag.cwiseInverse().asDiagonal() * compiled.Value(t.Y, x);
    const MatrixXd P = compiled.Value(t.P, x) * scale;
    FillGains(d, t.formulation, alpha, P, P * L, eps, tau, mu0, 1.0 / scale, mu2, margin_factor, &g, &L);
    return g;
  }
  FillGains(d, t.formulation, alpha, compiled.Value(t.P, x) * scale, compiled.Value(t.Y, x) * scale, eps, tau, mu0,
            1.0 / scale, mu2, margin_factor, &g);
  return g;
}

DesignSummary Run(const ObserverProblem& d, const DesignOptions& options, const TheoremOneProgram& t,
                  CompiledLmiProgram* exported, sdp::Solution* sol) {
  DesignSummary summary;
  const auto start = std::chrono::steady_clock::now();
  CompiledLmiProgram compiled = t.program.Compile();
  summary.lmi_size = compiled.problem.blocks[t.decrease_block].size;
  summary.num_variables = compiled.problem.num_variables();
  auto backend = SdpBackend::Create(options.backend);
  summary.solver = backend->Solve(compiled.problem, sol);
  summary.seconds = Seconds(start);
  if (summary.solver.status == sdp::SolverStatus::kPrimalInfeasible) {
    summary.status = DesignStatus::kInfeasible;
    summary.ray = CheckInfeasibilityRay(compiled.problem, sol->Y);
    summary.message = fmt::format(
        "the LMIs of Theorem 1 ({}) are infeasible: the solver ({}) returned a dual ray, checked on its "
        "own: {}",
        ToString(t.formulation), backend->name(), summary.ray.Report());
  } else if (!sdp::IsSolutionUsable(summary.solver.status)) {
    summary.status = DesignStatus::kSolverFailed;
    summary.message = "the SDP solver reached no conclusion: " + summary.solver.message;
  }
  if (exported) *exported = std::move(compiled);
  return summary;
}

}  // namespace

DesignSummary SolveTheoremOne(const ObserverProblem& d, const DesignOptions& options, GainFile* gains,
                              CompiledLmiProgram* exported) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("design options", "", error);
  const TheoremOneProgram t = BuildNormalised(d, options.formulation, options.alpha, options.solve_margin_factor);
  CompiledLmiProgram compiled;
  sdp::Solution sol;
  DesignSummary summary = Run(d, options, t, &compiled, &sol);
  if (summary.status == DesignStatus::kNotRun) {
    // User scaling (docs/paper-notes.md section 2, "Scale"): P = P'/mu1, ..., mu0 = mu0'/mu1.
    GainFile g = GainsFromNormalised(d, t, compiled, sol.x, options.alpha, options.margin_factor, 1.0 / options.mu1);
    summary.certificate = g.certificate;
    summary.mu = g.mu;
    g.solver_summary_json = SolverSummaryJson(summary.solver, options.backend.name);
    g.design_seconds = summary.seconds;
    if (g.certificate.holds) {
      summary.status = DesignStatus::kCertified;
      summary.message = fmt::format("certified by the independent recheck ({} with {})", ToString(t.formulation),
                                    options.backend.name);
      if (gains) *gains = std::move(g);
    } else {
      summary.status = DesignStatus::kRecheckFailed;
      summary.message = fmt::format(
          "the solver ({}) reports '{}', but the LMIs evaluated at its P and L = P^-1 Y do not hold with "
          "the required margin: a solver's 'solved' is not a certificate",
          options.backend.name, sdp::ToString(summary.solver.status));
    }
  }
  if (exported) *exported = std::move(compiled);
  return summary;
}

DesignSummary SolveFixedMu0(const ObserverProblem& d, const DesignOptions& options, double mu0) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("design options", "", error);
  if (!(mu0 > 0.0) || !std::isfinite(mu0)) throw InputError("design options", "mu0", "a positive number", fmt::format("{}", mu0));
  if (!options.fixed_mu0_direct) {
    // docs/lmi-derivations.md, "Conditioning": the subproblem at (alpha, mu0) is the
    // normalised problem after the exact change of variables (P, Y, eps, tau) = t (P', Y',
    // eps', tau'), mu1 = 1 / t, t = mu0 / mu0'. Solve that one (well posed: a strictly
    // infeasible alpha gives a ray there, while the compiled fixed-mu0 program is then only
    // weakly infeasible), map its solution to the scale mu0 and recheck there.
    const TheoremOneProgram t = BuildNormalised(d, options.formulation, options.alpha, options.solve_margin_factor);
    CompiledLmiProgram compiled;
    sdp::Solution sol;
    DesignSummary summary = Run(d, options, t, &compiled, &sol);
    if (summary.status == DesignStatus::kNotRun) {
      const VectorXd& x = sol.x;
      const double mu0n = compiled.Value(t.mu0_var, x)(0, 0);
      if (!(mu0n > 0.0)) {
        summary.status = DesignStatus::kSolverFailed;
        summary.message = fmt::format("the normalised problem returned mu0' = {:.3e} <= 0", mu0n);
        return summary;
      }
      const double s = mu0 / mu0n;
      const GainFile g = GainsFromNormalised(d, t, compiled, x, options.alpha, options.margin_factor, s);
      summary.certificate = g.certificate;
      summary.mu = g.mu;
      summary.status = g.certificate.holds ? DesignStatus::kCertified : DesignStatus::kRecheckFailed;
      summary.message = g.certificate.holds
                            ? fmt::format("solved (normalised, rescaled to mu0 = {:.3e}, mu1 = {:.6e}) and rechecked", mu0, 1.0 / s)
                            : "solved, but the recheck at the scale mu0 fails";
    }
    return summary;
  }
  if (d.sparsity.dilated)
    throw InputError("design options", "fixed_mu0_direct", "the normalised problem for local gains (not the direct one)");
  const TheoremOneProgram t = BuildFixedMu0(d, options.formulation, options.alpha, mu0, options.solve_margin_factor);
  CompiledLmiProgram compiled;
  sdp::Solution sol;
  DesignSummary summary = Run(d, options, t, &compiled, &sol);
  if (summary.status == DesignStatus::kNotRun) {
    const VectorXd& x = sol.x;
    const MatrixXd P = compiled.Value(t.P, x);
    const MatrixXd Y = compiled.Value(t.Y, x);
    const double eps = t.formulation == Formulation::kMultiplier ? 0.0 : compiled.Value(t.eps, x)(0, 0);
    VectorXd tau(t.tau.size());
    for (size_t k = 0; k < t.tau.size(); ++k) tau(k) = compiled.Value(t.tau[k], x)(0, 0);
    const double mu1 = compiled.Value(t.mu1, x)(0, 0);
    const double mu2 = std::max(0.0, compiled.Value(t.mu2, x)(0, 0));
    GainFile g;
    FillGains(d, t.formulation, options.alpha, P, Y, eps, tau, mu0, std::max(mu1, 1e-300), mu2,
              options.margin_factor, &g);
    summary.certificate = g.certificate;
    summary.mu = g.mu;
    summary.status = g.certificate.holds ? DesignStatus::kCertified : DesignStatus::kRecheckFailed;
    summary.message = g.certificate.holds ? "solved and rechecked" : "solved, but the recheck fails";
  }
  return summary;
}

}  // namespace rampart::design
