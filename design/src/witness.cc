// Structural witnesses (include/rampart/design/witness.h, NOTES.md section 3).
#include "rampart/design/witness.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <random>
#include <set>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "rampart/design/context.h"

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

std::vector<DecouplingWitness> FindDecouplingWitnesses(const model::ActmModel& model_in,
                                                       const model::StepInputs& inputs,
                                                       const model::Region& region,
                                                       const std::vector<int>& candidates,
                                                       const WitnessSearchOptions& options) {
  // The decoupling is a property of F = x + f (the ACTM dynamics), whatever A the design uses.
  const model::ActmModel model(model_in.network());
  const model::Network& net = model.network();
  const int n = model.num_states();
  const model::MinGraph g = model.BuildMinGraph(inputs);
  std::vector<DecouplingWitness> out;
  std::set<int> todo(candidates.begin(), candidates.end());
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> mode_pick(0, 2);
  const VectorXd crit = net.CriticalDensities();
  VectorXd x(n);
  // Candidate states: first line scans (every other state at a fraction of its box, the
  // candidate's density swept over its range: finds ramp queues in narrow regions), then
  // random samples (uniform, free-flow-biased or congestion-biased per coordinate).
  const std::vector<double> fractions = {0.02, 0.1, 0.3, 0.6};
  const int sweep = 40;
  const int num_scans = static_cast<int>(fractions.size() * candidates.size()) * sweep;
  for (int s = 0; s < num_scans + options.samples && !todo.empty(); ++s) {
    if (s < num_scans) {
      const int per_candidate = static_cast<int>(fractions.size()) * sweep;
      const int j = candidates[s / per_candidate];
      if (!todo.count(j)) continue;
      const double f = fractions[(s % per_candidate) / sweep];
      x = region.lower + f * (region.upper - region.lower);
      x(j) = region.lower(j) + (0.5 + s % sweep) / sweep * (region.upper(j) - region.lower(j));
    } else {
      for (int k = 0; k < n; ++k) {
        double lo = region.lower(k), hi = region.upper(k);
        const int mode = mode_pick(rng);
        if (mode == 1) hi = std::max(lo, std::min(hi, crit(k)));   // free-flowing cell
        if (mode == 2) lo = std::min(hi, std::max(lo, crit(k)));   // congested cell
        x(k) = lo + (hi - lo) * unit(rng);
      }
    }
    if (!model.InRegion(region, x, inputs)) continue;
    model::Regime regime;
    const MatrixXd J = model.Jacobian(x, inputs, &regime);
    for (auto it = todo.begin(); it != todo.end();) {
      const int j = *it;
      if (J.col(j).cwiseAbs().maxCoeff() > 1e-12) {
        ++it;
        continue;
      }
      // Interior along e_j: x +- t e_j stays in the region with the same regime.
      const double t = 1e-6 * std::max(1e-3, region.upper(j) - region.lower(j));
      bool interior = true;
      for (double sign : {-1.0, 1.0}) {
        VectorXd y = x;
        y(j) += sign * t;
        model::Regime other;
        if (!model.InRegion(region, y, inputs)) interior = false;
        else {
          model.Jacobian(y, inputs, &other);
          if (other.active != regime.active) interior = false;
        }
      }
      if (!interior) {
        ++it;
        continue;
      }
      DecouplingWitness w;
      w.state = j;
      w.x = x;
      w.regime = regime;
      // The nodes that read x_j, with their active branches.
      std::string active;
      std::map<int, std::string> kinds;
      for (int v = 0; v < g.NumNodes(); ++v) {
        bool reads = false;
        for (const model::Branch& b : g.nodes[v].branches)
          for (const auto& [k, c] : b.x_coeffs) reads = reads || (k == j && c != 0.0);
        if (!reads) continue;
        const model::Branch& b = g.nodes[v].branches[regime.active[v]];
        active += fmt::format("{}{} = {} [{}]", active.empty() ? "" : "; ", g.nodes[v].name, b.description,
                              model::ToString(b.kind));
        kinds[v] = model::ToString(b.kind);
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
      out.push_back(std::move(w));
      it = todo.erase(it);
      if (static_cast<int>(out.size()) >= options.max_witnesses) return out;
    }
  }
  return out;
}

}  // namespace rampart::design
