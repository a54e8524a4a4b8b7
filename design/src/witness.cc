// Structural witnesses (include/rampart/design/witness.h, docs/paper-notes.md section 3).
#include "rampart/design/witness.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <complex>
#include <map>
#include <random>
#include <set>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "design_detail.h"
#include "rampart/design/context.h"
#include "rampart/design/sdp_backend.h"

namespace rampart::design {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string StateList(const model::Network& net, const std::vector<int>& states) {
  std::string s;
  for (size_t k = 0; k < states.size(); ++k) s += (k ? "," : "") + StateToken(net, states[k]);
  return s;
}

std::vector<int> Unmeasured(const MatrixXd& C) {
  std::vector<int> out;
  for (int j = 0; j < C.cols(); ++j)
    if (C.col(j).cwiseAbs().maxCoeff() == 0.0) out.push_back(j);
  return out;
}

}  // namespace

UndetectableMode FindUndetectableMode(const MatrixXd& A, const MatrixXd& C, double alpha,
                                      const model::Network& network) {
  UndetectableMode w;
  const int n = static_cast<int>(A.rows());
  w.unmeasured_states = Unmeasured(C);
  const double threshold = std::sqrt(std::max(0.0, 1.0 - alpha));
  if (A.isIdentity(0.0)) {
    // null(C) = span of the unmeasured unit vectors; (A - L C) v = v for all L.
    if (w.unmeasured_states.empty()) return w;
    w.found = true;
    w.eigenvalue_modulus = 1.0;
    w.mode = VectorXd::Zero(n);
    w.mode(w.unmeasured_states[0]) = 1.0;
    w.support = {w.unmeasured_states[0]};
    const int j = w.unmeasured_states[0];
    w.explanation = fmt::format(
        "With A = I and {} sensors for {} states, C (p x n = {} x {}) has a {}-dimensional null space: the "
        "unmeasured states {}. Take v = e_{} ({}, not measured). Then C v = 0, so (A - L C) v = v for every "
        "gain L: an estimation error along v is left unchanged by the linear part of the error dynamics. "
        "In LMI 1 the Schur complement of the -P block at xi = (v, 0, ..., 0) is "
        "v'((alpha - 1) P + eps gamma^2 I) v + v'(P A - Y C)' P^-1 (P A - Y C) v = alpha v'P v + eps gamma^2 > 0 "
        "for every P > 0, Y, eps >= 0 (the same holds for the LMI as printed): no gain exists, whatever "
        "alpha, mu0 and mu1. With A = I only a sensor on every state (p = n) removes this obstruction; a "
        "Jacobian-based A (--A regime:uncongested) or the multiplier formulation can do better.",
        C.rows(), n, C.rows(), n, w.unmeasured_states.size(), StateList(network, w.unmeasured_states), j + 1,
        network.StateName(j));
    return w;
  }
  Eigen::EigenSolver<MatrixXd> es(A);
  const double scale = std::max(1.0, A.cwiseAbs().maxCoeff());
  for (int k = 0; k < n; ++k) {
    const std::complex<double> lambda = es.eigenvalues()(k);
    if (std::abs(lambda) < threshold) continue;
    Eigen::MatrixXcd stacked(n + C.rows(), n);
    stacked.topRows(n) = A.cast<std::complex<double>>() - lambda * Eigen::MatrixXcd::Identity(n, n);
    stacked.bottomRows(C.rows()) = C.cast<std::complex<double>>();
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(stacked, Eigen::ComputeFullV);
    const double smin = svd.singularValues()(n - 1);
    if (smin > 1e-9 * scale) continue;
    const Eigen::VectorXcd v = svd.matrixV().col(n - 1);
    w.found = true;
    w.eigenvalue_modulus = std::abs(lambda);
    w.mode = v.real().norm() >= v.imag().norm() ? VectorXd(v.real()) : VectorXd(v.imag());
    w.mode.normalize();
    for (int j = 0; j < n; ++j)
      if (std::abs(w.mode(j)) > 1e-8) w.support.push_back(j);
    w.explanation = fmt::format(
        "(A, C) has an unobservable mode: A v = lambda v with |lambda| = {:.4f} >= sqrt(1 - alpha) = {:.4f} and "
        "C v = 0 (v supported on {}). Then (A - L C) v = lambda v for every gain L, so V = e'P e along v "
        "cannot decrease by the factor 1 - alpha: LMI 1 fails at xi = (v, 0, ..., 0) for every P, Y. "
        "A sensor on one of {} removes this mode.",
        std::abs(lambda), threshold, StateList(network, w.support), StateList(network, w.support));
    return w;
  }
  return w;
}

namespace {

using detail::Allowed;

/// The witness record and its paragraph for state j decoupled at x (regime `regime`).
DecouplingWitness MakeWitness(const model::Network& net, const model::MinGraph& g, const model::Region& region,
                              int j, const VectorXd& x, const model::Regime& regime) {
  const VectorXd crit = net.CriticalDensities();
  DecouplingWitness w;
  w.state = j;
  w.x = x;
  w.regime = regime;
  // The nodes that read x_j, with their active branches.
  std::string active;
  for (int v = 0; v < g.NumNodes(); ++v) {
    bool reads = false;
    for (const model::Branch& b : g.nodes[v].branches)
      for (const auto& [k, c] : b.x_coeffs) reads = reads || (k == j && c != 0.0);
    if (!reads) continue;
    const model::Branch& b = g.nodes[v].branches[regime.active[v]];
    active += fmt::format("{}{} = {} [{}]", active.empty() ? "" : "; ", g.nodes[v].name, b.description,
                          model::ToString(b.kind));
  }
  w.active_branches = active;
  const double rho = x(j), rc = crit(j);
  if (j < net.num_sections) {
    const int o = g.section_outflow[j];
    const model::BranchKind ok = g.nodes[o].branches[regime.active[o]].kind;
    if (rho > rc && (ok == model::BranchKind::kDownstreamSupply || ok == model::BranchKind::kInput))
      w.kind = "queue tail";
    else if (ok == model::BranchKind::kDownstreamSupply || ok == model::BranchKind::kInput)
      w.kind = "section upstream of a merge at capacity";
    else
      w.kind = "section at capacity";
  } else if (j < net.num_sections + net.NumOnRamps()) {
    const int r = g.on_ramp_merge[j - net.num_sections];
    const model::BranchKind rk = g.nodes[r].branches[regime.active[r]].kind;
    w.kind = rk == model::BranchKind::kMergeCap ? "ramp queue (merge at its cap)"
             : rk == model::BranchKind::kMergeShare ? "ramp queue (merge limited by the section's supply)"
                                                     : "on-ramp with density-independent flows";
  } else {
    w.kind = "off-ramp with density-independent flows";
  }
  w.explanation = fmt::format(
      "{} at {}: at the state x below (in region '{}', rho_{} = {:.5f} veh/m, critical {:.5f}), every "
      "node that reads this density uses a branch that does not depend on it ({}). Column {} of the "
      "Jacobian of F = x + f is therefore e_{} on a neighbourhood of x: F(x + t e_{}) = F(x) + t e_{}. The "
      "state is not measured (C e_{} = 0), so an estimate xhat = x + t e_{} has the error e = t e_{} and "
      "e[k+1] = (I - L C) e + F(x) - F(xhat) = e for every gain L: without noise the error never decreases, "
      "V[k+1] = V[k] > (1 - alpha) V[k], and no constant gain has a quadratic certificate on a region that "
      "contains this regime. A sensor {} removes this witness.",
      w.kind, net.StateName(j), region.name, j + 1, rho, rc, active, j + 1, j + 1, j + 1, j + 1, j + 1, j + 1,
      j + 1, StateToken(net, j));
  return w;
}

/// The check every witness passes, by evaluating the model (independent of how x was
/// found): x in the region, column j of J_f zero at x, and x +- t e_j in the region with
/// the same regime.
bool VerifyWitness(const model::ActmModel& model, const model::StepInputs& inputs, const model::Region& region,
                   const VectorXd& x, int j, double t, model::Regime* regime) {
  if (!model.InRegion(region, x, inputs)) return false;
  const MatrixXd J = model.Jacobian(x, inputs, regime);
  if (J.col(j).cwiseAbs().maxCoeff() > 1e-12) return false;
  for (double sign : {-1.0, 1.0}) {
    VectorXd y = x;
    y(j) += sign * t;
    model::Regime other;
    if (!model.InRegion(region, y, inputs)) return false;
    model.Jacobian(y, inputs, &other);
    if (other.active != regime->active) return false;
  }
  return true;
}

/// Mixed-radix counter over the allowed branches of a list of nodes.
struct Odometer {
  std::vector<int> nodes;
  std::vector<std::vector<int>> choices;
  std::vector<size_t> digit;
  /// Product of the choice counts, saturated at `cap` + 1.
  long Count(long cap) const {
    long c = 1;
    for (const auto& ch : choices) {
      if (ch.empty()) return 0;
      if (c > cap / static_cast<long>(ch.size())) return cap + 1;
      c *= static_cast<long>(ch.size());
    }
    return c;
  }
  void Start(model::Regime* r) {
    digit.assign(nodes.size(), 0);
    for (size_t k = 0; k < nodes.size(); ++k) r->active[nodes[k]] = choices[k][0];
  }
  /// Advances; false after the last pattern.
  bool Next(model::Regime* r) {
    for (size_t k = 0; k < nodes.size(); ++k) {
      if (++digit[k] < choices[k].size()) {
        r->active[nodes[k]] = choices[k][digit[k]];
        return true;
      }
      digit[k] = 0;
      r->active[nodes[k]] = choices[k][0];
    }
    return false;
  }
};

/// max delta over x in the box s.t. every kept branch inequality holds with slack delta
/// (rows scaled to unit norm) and x_j is delta inside its bounds (an LP, solved as an SDP
/// with one diagonal block). Returns delta (-inf when the LP was not solved).
double MaxSlack(const model::RegimeAffine& ra, const std::vector<char>& keep_node, const model::Region& region,
                int j, SdpBackend* lp, VectorXd* x_out) {
  const int n = static_cast<int>(region.lower.size());
  std::vector<int> var_of(n, -1);
  int m = 0;
  for (int k = 0; k < n; ++k)
    if (k == j || region.upper(k) - region.lower(k) > 1e-15) var_of[k] = m++;
  const int delta = m++;
  std::vector<std::vector<sdp::Entry>> F(m + 1);
  int row = 0;
  auto add_row = [&](const std::vector<std::pair<int, double>>& coeffs, double constant) {
    // constant + sum coeffs z >= 0  <=>  X_row = sum F_i z_i - F_0 with F_0 = -constant.
    if (constant != 0.0) F[0].push_back({0, row, row, -constant});
    for (const auto& [i, v] : coeffs)
      if (v != 0.0) F[i + 1].push_back({0, row, row, v});
    ++row;
  };
  for (int r = 0; r < ra.inequalities.rows(); ++r) {
    if (!keep_node[ra.row_node_branch[r].first]) continue;
    VectorXd a = ra.inequalities.row(r).transpose();
    double b = ra.bounds(r);
    const double norm = a.norm();
    if (norm <= 1e-14) {
      if (b < -1e-12) return -INFINITY;  // a constant branch below the active one: never active
      continue;
    }
    a /= norm;
    b /= norm;
    // b - a'x - delta >= 0, fixed coordinates moved into the constant.
    std::vector<std::pair<int, double>> coeffs;
    for (int k = 0; k < n; ++k) {
      if (a(k) == 0.0) continue;
      if (var_of[k] < 0) b -= a(k) * region.lower(k);
      else coeffs.push_back({var_of[k], -a(k)});
    }
    coeffs.push_back({delta, -1.0});
    add_row(coeffs, b);
  }
  for (int k = 0; k < n; ++k) {
    if (var_of[k] < 0) continue;
    const double s = k == j ? -1.0 : 0.0;
    add_row({{var_of[k], 1.0}, {delta, s}}, -region.lower(k));  // x_k - lower_k (- delta) >= 0
    add_row({{var_of[k], -1.0}, {delta, s}}, region.upper(k));  // upper_k - x_k (- delta) >= 0
  }
  add_row({{delta, -1.0}}, 1.0);  // delta <= 1 keeps the LP bounded
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kDiagonal, row}};
  p.c = Eigen::VectorXd::Zero(m);
  p.c(delta) = -1.0;
  p.constraint_matrices = std::move(F);
  sdp::Solution sol;
  const sdp::SolverSummary s = lp->Solve(p, &sol);
  if (!sdp::IsSolutionUsable(s.status)) return -INFINITY;
  x_out->resize(n);
  for (int k = 0; k < n; ++k)
    (*x_out)(k) = var_of[k] < 0 ? region.lower(k)
                                : std::clamp(sol.x(var_of[k]), region.lower(k), region.upper(k));
  return sol.x(delta);
}

/// The exhaustive search for one state (witness.h, FindDecouplingWitnesses steps 1-3).
/// Returns true with a verified witness state in *x; fills `stat`.
bool ExhaustiveSearch(const model::ActmModel& model, const model::StepInputs& inputs, const model::MinGraph& g,
                      const model::Region& region, const std::vector<char>& restricted, int j, long limit,
                      SdpBackend* lp, const std::function<bool()>& out_of_time, StateWitnessSearch* stat,
                      VectorXd* x, model::Regime* regime_out) {
  const int nn = g.NumNodes();
  auto finite = [&](int v, int b) { return std::isfinite(g.nodes[v].branches[b].constant); };
  // Nodes whose value depends on x_j (topological order: references have smaller indices).
  std::vector<char> desc(nn, 0);
  for (int v = 0; v < nn; ++v)
    for (int b = 0; b < static_cast<int>(g.nodes[v].branches.size()); ++b) {
      if (!finite(v, b)) continue;
      for (const auto& [k, c] : g.nodes[v].branches[b].x_coeffs) desc[v] |= (k == j && c != 0.0);
      for (const auto& [k, c] : g.nodes[v].branches[b].node_coeffs) desc[v] |= (desc[k] && c != 0.0);
    }
  // Nodes whose branch inequalities matter: desc, the restricted ones, and their inputs.
  std::vector<char> rel(nn, 0);
  for (int v = 0; v < nn; ++v) rel[v] = desc[v] || restricted[v];
  for (int v = nn - 1; v >= 0; --v) {
    if (!rel[v]) continue;
    for (int b = 0; b < static_cast<int>(g.nodes[v].branches.size()); ++b)
      if (finite(v, b))
        for (const auto& [k, c] : g.nodes[v].branches[b].node_coeffs) rel[k] = 1;
  }
  Odometer on_desc, on_rest;
  model::Regime regime;
  regime.active.assign(nn, 0);
  for (int v = 0; v < nn; ++v) {
    std::vector<int> ch;
    for (int b = 0; b < static_cast<int>(g.nodes[v].branches.size()); ++b)
      if (finite(v, b) && Allowed(region, v, b)) ch.push_back(b);
    if (ch.empty()) return false;  // empty region (MakeRegion rejects it)
    regime.active[v] = ch[0];
    if (desc[v]) {
      on_desc.nodes.push_back(v);
      on_desc.choices.push_back(ch);
    } else if (rel[v]) {
      on_rest.nodes.push_back(v);
      on_rest.choices.push_back(ch);
    }
  }
  stat->patterns = on_desc.Count(limit);
  const long completions = on_rest.Count(limit);
  if (stat->patterns > limit || completions > limit) {
    stat->outcome = WitnessOutcome::kNotExhaustive;
    return false;
  }
  const int n = static_cast<int>(g.output.rows());
  VectorXd gj = VectorXd::Zero(nn);
  double best_delta = 0.0;
  on_desc.Start(&regime);
  bool more = !on_desc.nodes.empty();
  do {
    // df/dx_j in this pattern: d v / d x_j node by node, then (T/l) output.
    for (int v : on_desc.nodes) {
      const model::Branch& br = g.nodes[v].branches[regime.active[v]];
      double d = 0.0;
      for (const auto& [k, c] : br.x_coeffs) d += k == j ? c : 0.0;
      for (const auto& [k, c] : br.node_coeffs) d += c * gj(k);
      gj(v) = d;
    }
    double dmax = 0.0;
    for (int r = 0; r < n; ++r) {
      double s = 0.0;
      for (int v : on_desc.nodes) s += g.output(r, v) * gj(v);
      dmax = std::max(dmax, std::abs(g.scale * s));
    }
    if (dmax <= 1e-12) {
      ++stat->decoupling_patterns;
      if (stat->regimes_checked + completions > limit) {
        stat->outcome = WitnessOutcome::kNotExhaustive;
        return false;
      }
      on_rest.Start(&regime);
      bool more_rest = !on_rest.nodes.empty();
      do {
        if (out_of_time()) {
          stat->outcome = WitnessOutcome::kNotDecided;
          return false;
        }
        ++stat->regimes_checked;
        const model::RegimeAffine ra = g.Affine(regime);
        VectorXd cand;
        const double delta = MaxSlack(ra, rel, region, j, lp, &cand);
        // Keep the most robust witness (largest slack): a queue tail rather than a
        // section held in the 0.5 % gap between v_f rho_c and w_c (rho_m - rho_c).
        if (delta > 1e-9 && delta > best_delta) {
          model::Regime found;
          if (VerifyWitness(model, inputs, region, cand, j, 0.5 * delta, &found)) {
            *x = cand;
            *regime_out = found;
            best_delta = delta;
          }
        }
      } while (more_rest && on_rest.Next(&regime));
    }
  } while (more && on_desc.Next(&regime));
  if (best_delta > 0.0) {
    stat->outcome = WitnessOutcome::kWitness;
    return true;
  }
  stat->outcome = stat->decoupling_patterns == 0 ? WitnessOutcome::kNoDecouplingPattern
                                                 : WitnessOutcome::kNoRealizablePattern;
  return false;
}

// The nodes whose branches the region restricts: a branch the region forbids could be
// active on its box.
std::vector<char> RestrictedWitnessNodes(const model::ActmModel& model, const model::StepInputs& inputs,
                                         const model::MinGraph& g, const model::Region& region) {
  model::Region box = region;
  box.allowed.clear();
  const model::JacobianEnclosure enc = model.EncloseJacobian(box, inputs);
  std::vector<char> restricted(g.NumNodes(), 0);
  for (int v = 0; v < g.NumNodes(); ++v)
    for (int b = 0; b < static_cast<int>(g.nodes[v].branches.size()); ++b)
      if (!Allowed(region, v, b) && std::isfinite(g.nodes[v].branches[b].constant) &&
          (enc.possibly_active.empty() || enc.possibly_active[v][b]))
        restricted[v] = 1;
  return restricted;
}

// A random state of the region's box, each coordinate uniform, free-flow-biased or
// congestion-biased.
void DrawWitnessSample(const model::Region& region, const VectorXd& crit, std::mt19937* rng,
                       std::uniform_real_distribution<double>* unit, std::uniform_int_distribution<int>* mode_pick,
                       VectorXd* x) {
  for (int k = 0; k < static_cast<int>(x->size()); ++k) {
    double lo = region.lower(k), hi = region.upper(k);
    const int mode = (*mode_pick)(*rng);
    if (mode == 1) hi = std::max(lo, std::min(hi, crit(k)));  // free-flowing cell
    if (mode == 2) lo = std::min(hi, std::max(lo, crit(k)));  // congested cell
    (*x)(k) = lo + (hi - lo) * (*unit)(*rng);
  }
}

}  // namespace

std::string ToString(WitnessOutcome o) {
  switch (o) {
    case WitnessOutcome::kWitness: return "witness";
    case WitnessOutcome::kNoDecouplingPattern: return "no decoupling pattern (proved)";
    case WitnessOutcome::kNoRealizablePattern: return "no realizable decoupling regime (LPs)";
    case WitnessOutcome::kNotExhaustive: return "not exhaustive (sampled)";
    case WitnessOutcome::kNotDecided: return "not decided (time limit)";
  }
  return "unknown";
}

std::vector<DecouplingWitness> FindDecouplingWitnesses(const model::ActmModel& model_in,
                                                       const model::StepInputs& inputs,
                                                       const model::Region& region,
                                                       const std::vector<int>& candidates,
                                                       const WitnessSearchOptions& options,
                                                       std::vector<StateWitnessSearch>* report) {
  // The decoupling is a property of F = x + f (the ACTM dynamics), whatever A the design uses.
  const model::ActmModel model(model_in.network());
  const model::Network& net = model.network();
  const int n = model.num_states();
  const model::MinGraph g = model.BuildMinGraph(inputs);
  std::vector<DecouplingWitness> out;
  std::vector<StateWitnessSearch> local;
  std::vector<StateWitnessSearch>& stats = report ? *report : local;
  stats.clear();
  std::set<int> todo;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const std::function<bool()> out_of_time = [&] {
    return options.time_limit_seconds > 0.0 && elapsed() > options.time_limit_seconds;
  };
  auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  if (options.exhaustive) {
    const std::vector<char> restricted = RestrictedWitnessNodes(model, inputs, g, region);
    BackendOptions lp_options;
    auto lp = SdpBackend::Create(lp_options);
    for (size_t c = 0; c < candidates.size(); ++c) {
      const int j = candidates[c];
      StateWitnessSearch s;
      s.state = j;
      VectorXd x;
      model::Regime regime;
      if (out_of_time()) {
        s.outcome = WitnessOutcome::kNotDecided;
      } else if (static_cast<int>(out.size()) < options.max_witnesses &&
                 ExhaustiveSearch(model, inputs, g, region, restricted, j, options.max_patterns_per_state, lp.get(),
                                  out_of_time, &s, &x, &regime)) {
        out.push_back(MakeWitness(net, g, region, j, x, regime));
      } else if (s.outcome == WitnessOutcome::kNotExhaustive) {
        todo.insert(j);
      }
      stats.push_back(s);
      say(fmt::format("witness search: state {} of {} ({}): {}, {} patterns, {} LPs, {:.1f} s", c + 1,
                      candidates.size(), net.StateName(j), ToString(s.outcome), s.patterns, s.regimes_checked,
                      elapsed()));
    }
  } else {
    for (int j : candidates) {
      StateWitnessSearch s;
      s.state = j;
      stats.push_back(s);
      todo.insert(j);
    }
  }
  if (todo.empty() || static_cast<int>(out.size()) >= options.max_witnesses) return out;
  // Sampling for the states the enumeration could not cover: first line scans (every
  // other state at a fraction of its box, the candidate's density swept over its range:
  // finds ramp queues in narrow regions), then random samples (uniform, free-flow-biased
  // or congestion-biased per coordinate).
  std::vector<int> sampled(todo.begin(), todo.end());
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> mode_pick(0, 2);
  const VectorXd crit = net.CriticalDensities();
  VectorXd x(n);
  const std::vector<double> fractions = {0.02, 0.1, 0.3, 0.6};
  const int sweep = 40;
  const int per_candidate = static_cast<int>(fractions.size()) * sweep;
  const int num_scans = static_cast<int>(sampled.size()) * per_candidate;
  for (int s = 0; s < num_scans + options.samples && !todo.empty(); ++s) {
    if (s % 2048 == 0) {
      if (out_of_time()) {
        for (StateWitnessSearch& st : stats)
          if (todo.count(st.state)) st.outcome = WitnessOutcome::kNotDecided;
        say(fmt::format("witness search: time limit after {} of {} scans and samples; {} state(s) not decided",
                        s, num_scans + options.samples, todo.size()));
        return out;
      }
      if (s > 0 && elapsed() > 1.0)
        say(fmt::format("witness search: {} of {} scans and samples, {} state(s) open, {:.1f} s", s,
                        num_scans + options.samples, todo.size(), elapsed()));
    }
    if (s < num_scans) {
      const int j = sampled[s / per_candidate];
      if (!todo.count(j)) continue;
      const double f = fractions[(s % per_candidate) / sweep];
      x = region.lower + f * (region.upper - region.lower);
      x(j) = region.lower(j) + (0.5 + s % sweep) / sweep * (region.upper(j) - region.lower(j));
    } else {
      DrawWitnessSample(region, crit, &rng, &unit, &mode_pick, &x);
    }
    if (!model.InRegion(region, x, inputs)) continue;
    const MatrixXd J = model.Jacobian(x, inputs);
    for (auto it = todo.begin(); it != todo.end();) {
      const int j = *it;
      if (J.col(j).cwiseAbs().maxCoeff() > 1e-12) {
        ++it;
        continue;
      }
      const double t = 1e-6 * std::max(1e-3, region.upper(j) - region.lower(j));
      model::Regime regime;
      if (!VerifyWitness(model, inputs, region, x, j, t, &regime)) {
        ++it;
        continue;
      }
      out.push_back(MakeWitness(net, g, region, j, x, regime));
      for (StateWitnessSearch& st : stats)
        if (st.state == j) st.outcome = WitnessOutcome::kWitness;
      it = todo.erase(it);
      if (static_cast<int>(out.size()) >= options.max_witnesses) return out;
    }
  }
  return out;
}

}  // namespace rampart::design
