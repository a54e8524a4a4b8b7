// Attempts to break the componentwise bound (theorem C, docs/lmi-derivations.md
// "Componentwise bound" and "Over a window"; verify/src/componentwise_bound.h) on random
// small networks (ramps, lanes, capacities, per-cell lengths, split ratios 0 and 1, xi 0),
// random gains (zero, sparse, dense, large) and random pairs (x, xhat) in and near the
// physical box, many of them straddling the critical or the jam density:
//  - one step: with b = |x - xhat| the next bound covers |F(x) - F(xhat) - L C (x - xhat)|,
//    also for a model whose linear part A is not the identity (F is the same ACTM step);
//  - windows of up to 30 steps of the observer e[k+1] = F(x) - F(xhat) - L C e + w1 - L w2
//    with jumps of the truth (so that the regimes change inside a window).
// The reference is the model's own step (ActmModel::Step, the hand-written kernel, not the
// min graph the bound reads). Any |e_i| above b_i beyond rounding is a false certificate.
#include "../../verify/src/componentwise_bound.h"

#include <Eigen/Core>
#include <algorithm>
#include <boost/test/unit_test.hpp>
#include <random>
#include <string>

#include "rampart/model/actm.h"

namespace {

namespace model = rampart::model;
namespace verify = rampart::verify;

using CwRng = std::mt19937_64;

double CwUniform(CwRng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}
int CwPick(CwRng& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }
bool CwCoin(CwRng& rng, double p) { return CwUniform(rng, 0.0, 1.0) < p; }

/// A random network of 1 to 5 sections: ramps anywhere, sometimes lanes, reduced
/// capacities (trapezoidal cells) and per-cell lengths (within the CFL condition).
model::Network RandomCwNetwork(CwRng& rng) {
  model::Network net;
  net.num_sections = CwPick(rng, 1, 5);
  for (int i = 0; i < net.num_sections; ++i) {
    if (CwCoin(rng, 0.4)) net.on_ramp_sections.push_back(i);
    if (CwCoin(rng, 0.4)) net.off_ramp_sections.push_back(i);
  }
  if (CwCoin(rng, 0.3))
    for (int i = 0; i < net.num_sections; ++i) net.lanes.push_back(CwPick(rng, 1, 3));
  if (CwCoin(rng, 0.3))
    for (int i = 0; i < net.num_sections; ++i)
      net.capacities.push_back(net.Lanes(i) * net.fd.Capacity() *
                               (CwCoin(rng, 0.5) ? 1.0 : CwUniform(rng, 0.4, 1.0)));
  if (CwCoin(rng, 0.4)) {
    for (int i = 0; i < net.num_sections; ++i)
      net.cell_lengths.push_back(CwUniform(rng, 30.0, 400.0));
    for (size_t r = 0; r < net.on_ramp_sections.size(); ++r)
      net.on_ramp_lengths.push_back(CwUniform(rng, 30.0, 400.0));
    for (size_t r = 0; r < net.off_ramp_sections.size(); ++r)
      net.off_ramp_lengths.push_back(CwUniform(rng, 30.0, 400.0));
  }
  net.Validate("componentwise_bound_test");
  return net;
}

/// Inputs with the edge cases: u = 0, beta in {0, 1}, xi in {0, w_c}.
model::StepInputs RandomCwInputs(const model::Network& net, CwRng& rng) {
  model::StepInputs in;
  in.u = Eigen::VectorXd(net.NumInputs());
  for (int r = 0; r < in.u.size(); ++r)
    in.u[r] = CwCoin(rng, 0.15) ? 0.0 : CwUniform(rng, 0.0, 1.5);
  in.beta = Eigen::VectorXd(net.NumOffRamps());
  for (int l = 0; l < in.beta.size(); ++l) {
    const int c = CwPick(rng, 0, 3);
    in.beta[l] = c == 0 ? 0.0 : c == 1 ? 1.0 : CwUniform(rng, 0.0, 1.0);
  }
  const double wc = net.fd.congestion_wave_speed;
  in.xi = Eigen::VectorXd(net.NumOnRamps());
  for (int j = 0; j < in.xi.size(); ++j) {
    const int c = CwPick(rng, 0, 3);
    in.xi[j] = c == 0 ? 0.0 : c == 1 ? wc : CwUniform(rng, 0.0, wc);
  }
  return in;
}

/// A density of state j: uniform on [-5%, 105%] of the jam density, or near 0, the
/// critical or the jam density (where the branches switch).
double RandomCwDensity(const model::Network& net, int j, CwRng& rng) {
  const double jam = net.JamDensity(j), crit = net.CriticalDensity(j);
  const double near = 0.02 * jam * CwUniform(rng, -1.0, 1.0);
  switch (CwPick(rng, 0, 5)) {
    case 0:
      return near;
    case 1:
      return crit + near;
    case 2:
      return jam + near;
    default:
      return CwUniform(rng, -0.05 * jam, 1.05 * jam);
  }
}

/// Sensors on a random subset of states (at least one), C = rows of the identity; a gain
/// that is zero, sparse (local), dense, or large (the observer may diverge).
void RandomCwGain(int n, CwRng& rng, Eigen::MatrixXd* C, Eigen::MatrixXd* L) {
  std::vector<int> sensors;
  for (int j = 0; j < n; ++j)
    if (CwCoin(rng, 0.5)) sensors.push_back(j);
  if (sensors.empty()) sensors.push_back(CwPick(rng, 0, n - 1));
  const int p = static_cast<int>(sensors.size());
  *C = Eigen::MatrixXd::Zero(p, n);
  for (int s = 0; s < p; ++s) (*C)(s, sensors[s]) = 1.0;
  std::normal_distribution<double> normal;
  *L = Eigen::MatrixXd::Zero(n, p);
  const int kind = CwPick(rng, 0, 3);
  const double scale = kind == 3 ? 3.0 : CwUniform(rng, 0.0, 1.0);
  for (int i = 0; i < n; ++i)
    for (int s = 0; s < p; ++s) {
      if (kind == 0) continue;
      if (kind == 1 && std::abs(i - sensors[s]) > 1) continue;
      (*L)(i, s) = scale * normal(rng);
    }
}

struct CwCase {
  model::Network net;
  model::ActmModel model;
  model::StepInputs inputs;
  model::MinGraph graph;
  Eigen::MatrixXd C, L;
  explicit CwCase(CwRng& rng, bool random_linear_part = false)
      : net(RandomCwNetwork(rng)), model(MakeModel(net, rng, random_linear_part)) {
    inputs = RandomCwInputs(net, rng);
    model.ValidateInputs(inputs);
    graph = model.BuildMinGraph(inputs);
    RandomCwGain(net.NumStates(), rng, &C, &L);
  }
  static model::ActmModel MakeModel(const model::Network& net, CwRng& rng,
                                    bool random_linear_part) {
    if (!random_linear_part) return model::ActmModel(net);
    const int n = net.NumStates();
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) A(i, j) += CwUniform(rng, -0.3, 0.3);
    return model::ActmModel(net, A);
  }
  Eigen::VectorXd F(const Eigen::VectorXd& x) const {
    Eigen::VectorXd out(x.size());
    model.Step(x, inputs, out);
    return out;
  }
  Eigen::VectorXd RandomState(CwRng& rng) const {
    Eigen::VectorXd x(net.NumStates());
    for (int j = 0; j < x.size(); ++j) x[j] = RandomCwDensity(net, j, rng);
    return x;
  }
  /// xhat: independent of x, or x moved in a few components (pairs on both sides of a switch).
  Eigen::VectorXd Partner(const Eigen::VectorXd& x, CwRng& rng) const {
    if (CwCoin(rng, 0.3)) return RandomState(rng);
    Eigen::VectorXd xhat = x;
    for (int j = 0; j < x.size(); ++j)
      if (CwCoin(rng, 0.5)) xhat[j] += 0.05 * net.JamDensity(j) * CwUniform(rng, -1.0, 1.0);
    return xhat;
  }
};

/// A reset level so far above every density that it never lowers b (a_i enters the
/// rounding allowance only: 1e-12 a_i = 1e-12 veh/m).
Eigen::VectorXd CwNoReset(int n) { return Eigen::VectorXd::Constant(n, 1e3); }

/// One step from b = |x - xhat| on `pairs` random pairs of `networks` random cases; returns
/// the violations and the largest |e_i| / b_i.
verify::ComponentwiseTotals OneStepAttempts(int networks, int pairs, bool random_linear_part,
                                            uint64_t seed) {
  CwRng rng(seed);
  verify::ComponentwiseTotals total;
  for (int c = 0; c < networks; ++c) {
    const CwCase cs(rng, random_linear_part);
    const int n = cs.net.NumStates();
    const Eigen::VectorXd zero_w1 = Eigen::VectorXd::Zero(n),
                          zero_w2 = Eigen::VectorXd::Zero(cs.C.rows());
    for (int k = 0; k < pairs; ++k) {
      const Eigen::VectorXd x = cs.RandomState(rng), xhat = cs.Partner(x, rng);
      const Eigen::VectorXd e = x - xhat;
      rampart::verify::detail::ComponentwiseBound bound(n, 0);
      verify::ComponentwiseTotals first, next;
      bound.Score(0, e, e.cwiseAbs(), false, 1.0, &first, nullptr);  // b = |e|
      bound.Update(cs.model, cs.graph, x, xhat, cs.L, cs.C, zero_w1, zero_w2);
      const Eigen::VectorXd e_next = cs.F(x) - cs.F(xhat) - cs.L * (cs.C * e);
      bound.Score(1, e_next, CwNoReset(n), false, 1.0, &next, nullptr);
      total.Add(next);
    }
  }
  return total;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(componentwise_bound_test)

BOOST_AUTO_TEST_CASE(one_step_bound_covers_random_pairs_on_random_networks) {
  // 200 networks x 40 pairs = 8000 steps. The ratio |e_i| / b_i reaches about 1 (the bound
  // is attained where the pair stays in one regime), never above 1 + 1e-9.
  const verify::ComponentwiseTotals t = OneStepAttempts(200, 40, false, 13);
  BOOST_TEST_MESSAGE("one step: worst |e_i| / b_i = " << t.worst_ratio);
  BOOST_CHECK_EQUAL(t.violations, 0);
  BOOST_CHECK_LE(t.worst_ratio, 1.0 + 1e-9);
  BOOST_CHECK_GT(t.worst_ratio, 0.9);  // the attempts come close to the bound
}

BOOST_AUTO_TEST_CASE(one_step_bound_covers_random_pairs_with_a_linear_part) {
  // F(x) = A x + f(x) is the same ACTM step whatever A: the bound must not change with A.
  const verify::ComponentwiseTotals t = OneStepAttempts(100, 40, true, 17);
  BOOST_TEST_MESSAGE("one step, A != I: worst |e_i| / b_i = " << t.worst_ratio);
  BOOST_CHECK_EQUAL(t.violations, 0);
  BOOST_CHECK_LE(t.worst_ratio, 1.0 + 1e-9);
}

BOOST_AUTO_TEST_CASE(window_bound_covers_observer_runs_with_jumps) {
  // Observer runs of 2 h + 3 steps, window h in [1, 30]: the truth follows F plus a small
  // process error, with jumps (a large w1) on some steps that move it across critical and
  // jam densities, and on others a move of both states to a random point (same e, new
  // regime); readings with noise w2. The window's product bound is min'ed into the
  // one-step recursion every h steps; both must hold.
  CwRng rng(23);
  verify::ComponentwiseTotals total, one_step;  // one_step: the same runs without the window
  int64_t windows = 0, lower_steps = 0;  // lower_steps: max_i b_i 1% below the one-step bound's
  for (int r = 0; r < 300; ++r) {
    const CwCase cs(rng, r % 2 == 1);  // every other run with A != I
    const int n = cs.net.NumStates(), p = static_cast<int>(cs.C.rows());
    const int h = CwPick(rng, 1, 30);
    rampart::verify::detail::ComponentwiseBound bound(n, h), one(n, 0);
    Eigen::VectorXd x = cs.RandomState(rng), xhat = cs.Partner(x, rng);
    Eigen::VectorXd w1(n), w2(p);
    const int steps = 2 * h + 3;
    for (int k = 0; k <= steps; ++k) {
      const Eigen::VectorXd e = x - xhat;
      const Eigen::VectorXd a = k == 0 ? Eigen::VectorXd(e.cwiseAbs()) : CwNoReset(n);
      verify::ComponentwiseTotals with_window, without;
      bound.Score(k, e, a, false, 1.0, &with_window, nullptr);
      one.Score(k, e, a, false, 1.0, &without, nullptr);
      total.Add(with_window);
      one_step.Add(without);
      if (with_window.bound_sum < 0.99 * without.bound_sum) ++lower_steps;
      // A diverging observer: stop at |e| > 1 veh/m, far below the reset level 1e3 (b = min(b, a)
      // stays valid).
      if (k == steps || e.cwiseAbs().maxCoeff() > 1.0) break;
      const bool jump = CwCoin(rng, 0.2), shift = CwCoin(rng, 0.3);
      for (int j = 0; j < n; ++j)
        w1[j] = (jump ? 0.3 : 0.002) * cs.net.JamDensity(j) * CwUniform(rng, -1.0, 1.0);
      for (int s = 0; s < p; ++s)
        w2[s] = CwCoin(rng, 0.5) ? 0.0 : 0.002 * CwUniform(rng, -1.0, 1.0);
      Eigen::VectorXd x_next = cs.F(x) + w1;
      Eigen::VectorXd xhat_next = cs.F(xhat) + cs.L * (cs.C * x + w2 - cs.C * xhat);
      if (shift) {
        // Both states moved by the same amount: e keeps the recursion (theorem C reads only
        // e[k+1] = F(x) - F(xhat) - L C e + w1 - L w2), the regime changes with no w1: the
        // bound stays tight where the window's product matters (the order of its factors).
        const Eigen::VectorXd moved = cs.RandomState(rng);
        xhat_next += moved - x_next;
        x_next = moved;
      }
      bound.Update(cs.model, cs.graph, x, xhat, cs.L, cs.C, w1, w2);
      one.Update(cs.model, cs.graph, x, xhat, cs.L, cs.C, w1, w2);
      if ((k + 1) % h == 0) ++windows;
      x = x_next;
      xhat = xhat_next;
    }
  }
  BOOST_TEST_MESSAGE("windows: " << windows << ", worst |e_i| / b_i = " << total.worst_ratio
                                 << " (one step only: " << one_step.worst_ratio
                                 << "), steps with the window's bound lower: " << lower_steps);
  BOOST_CHECK_EQUAL(total.violations, 0);
  BOOST_CHECK_LE(total.worst_ratio, 1.0 + 1e-9);
  // The product is what is tested here: it lowers the bound (else a wrong one could hide).
  BOOST_CHECK_GT(lower_steps, 300);  // 767 of about 10000 steps
}

BOOST_AUTO_TEST_SUITE_END()
