// P-norm projection onto a box (include/rampart/verify/projection.h): it is the
// exact minimiser (checked against enumerating every active set), it is
// non-expansive in the P-norm towards points of the box, and the clamp is not.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "rampart/model/random.h"
#include "rampart/verify/projection.h"

namespace {

using rampart::verify::PNormBoxProjector;

double PNormSquared(const Eigen::MatrixXd& P, const Eigen::VectorXd& d) { return d.dot(P * d); }

Eigen::MatrixXd RandomSpd(int n, rampart::model::Random& rng) {
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = rng.Normal();
  // Strongly coupled (far from diagonal), condition number moderate.
  return M * M.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
}

/// Reference: the minimiser over every assignment of each coordinate to {free, lower,
/// upper} (3^n equality-constrained problems), keeping the feasible one of least cost.
Eigen::VectorXd BruteForce(const Eigen::MatrixXd& P, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                           const Eigen::VectorXd& xi) {
  const int n = static_cast<int>(xi.size());
  int patterns = 1;
  for (int i = 0; i < n; ++i) patterns *= 3;
  double best = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_v = xi;
  for (int code = 0; code < patterns; ++code) {
    Eigen::VectorXi st(n);
    for (int i = 0, c = code; i < n; ++i, c /= 3) st[i] = c % 3;  // 0 free, 1 lower, 2 upper
    Eigen::VectorXd v = xi;
    std::vector<int> free;
    for (int i = 0; i < n; ++i) {
      if (st[i] == 1) v[i] = lo[i];
      if (st[i] == 2) v[i] = hi[i];
      if (st[i] == 0) free.push_back(i);
    }
    if (!free.empty()) {
      const int f = static_cast<int>(free.size());
      Eigen::MatrixXd A(f, f);
      Eigen::VectorXd b(f);
      for (int a = 0; a < f; ++a) {
        b[a] = 0.0;
        for (int j = 0; j < n; ++j)
          if (st[j] != 0) b[a] -= P(free[a], j) * (v[j] - xi[j]);
        for (int c = 0; c < f; ++c) A(a, c) = P(free[a], free[c]);
      }
      const Eigen::VectorXd d = A.llt().solve(b);
      for (int a = 0; a < f; ++a) v[free[a]] = xi[free[a]] + d[a];
    }
    bool feasible = true;
    for (int i = 0; i < n; ++i) feasible = feasible && v[i] >= lo[i] - 1e-15 && v[i] <= hi[i] + 1e-15;
    if (!feasible) continue;
    const double cost = PNormSquared(P, v - xi);
    if (cost < best) best = cost, best_v = v;
  }
  return best_v;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(projection_test)

BOOST_AUTO_TEST_CASE(equals_the_enumerated_minimiser) {
  rampart::model::Random rng(3);
  const int n = 5;
  int changed = 0, multi_iteration = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::MatrixXd P = RandomSpd(n, rng);
    Eigen::VectorXd lo(n), hi(n), xi(n);
    for (int i = 0; i < n; ++i) {
      lo[i] = rng.Uniform() - 1.0;
      hi[i] = lo[i] + 0.2 + rng.Uniform();
      xi[i] = 3.0 * rng.Uniform() - 1.5;
    }
    PNormBoxProjector projector(P, lo, hi);
    Eigen::VectorXd v = xi;
    const bool moved = projector.Project(v);
    const Eigen::VectorXd ref = BruteForce(P, lo, hi, xi);
    // Same point to rounding (the problem is strictly convex: one minimiser).
    BOOST_REQUIRE_SMALL((v - ref).lpNorm<Eigen::Infinity>(), 1e-10);
    changed += moved;
    multi_iteration += projector.last_iterations() > 1;
  }
  // Most draws are outside the box, and the clamp start is often not the answer.
  BOOST_CHECK_GT(changed, 150);
  BOOST_CHECK_GT(multi_iteration, 50);
}

BOOST_AUTO_TEST_CASE(inside_the_box_is_left_alone) {
  const Eigen::MatrixXd P = (Eigen::MatrixXd(2, 2) << 2.0, 0.5, 0.5, 1.0).finished();
  PNormBoxProjector projector(P, Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1.0, 1.0));
  Eigen::VectorXd v = Eigen::Vector2d(0.25, 1.0);
  BOOST_CHECK(!projector.Project(v));
  BOOST_CHECK_EQUAL(v[0], 0.25);
  BOOST_CHECK_EQUAL(v[1], 1.0);
}

BOOST_AUTO_TEST_CASE(non_expansive_in_the_p_norm_where_the_clamp_is_not) {
  // Hand example: P = [1 0.9; 0.9 1], box [0, 1]^2, xi = (-0.5, 1), y = (0, 0.5).
  // The clamp gives (0, 1): |y - clamp|_P^2 = 0.25 > |y - xi|_P^2 = 0.25 + 0.25 - 2 0.9 0.25 = 0.05.
  const Eigen::MatrixXd P = (Eigen::MatrixXd(2, 2) << 1.0, 0.9, 0.9, 1.0).finished();
  const Eigen::Vector2d lo(0.0, 0.0), hi(1.0, 1.0), y(0.0, 0.5);
  const Eigen::VectorXd xi = Eigen::Vector2d(-0.5, 1.0);
  const Eigen::VectorXd clamp = Eigen::Vector2d(0.0, 1.0);
  BOOST_CHECK_CLOSE(PNormSquared(P, y - xi), 0.05, 1e-10);
  BOOST_CHECK_CLOSE(PNormSquared(P, y - clamp), 0.25, 1e-10);
  PNormBoxProjector projector(P, lo, hi);
  Eigen::VectorXd v = xi;
  BOOST_REQUIRE(projector.Project(v));
  // The P-projection: v0 = 0 (lower bound) and v1 minimises (v1 - 1)^2 + 2 0.9 (0.5)(v1 - 1):
  // v1 = 1 - 0.45 = 0.55 (inside [0, 1]); KKT: g = P (v - xi) = P (0.5, -0.45)
  // = (0.5 - 0.405, 0.45 - 0.45) = (0.095, 0), and g0 >= 0 at the lower bound.
  BOOST_CHECK_SMALL(v[0], 1e-15);
  BOOST_CHECK_CLOSE(v[1], 0.55, 1e-10);
  BOOST_CHECK_LE(PNormSquared(P, y - v), PNormSquared(P, y - xi) * (1.0 + 1e-12));

  // Random check on a strongly coupled P in n = 8: every y of the box is no farther
  // from the projection than from xi; the clamp fails this for some draws.
  rampart::model::Random rng(17);
  const int n = 8;
  const Eigen::MatrixXd Q = RandomSpd(n, rng);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n), one = Eigen::VectorXd::Ones(n);
  PNormBoxProjector big(Q, zero, one);
  int clamp_expands = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::VectorXd x(n), yy(n);
    for (int i = 0; i < n; ++i) x[i] = 2.0 * rng.Uniform() - 0.5, yy[i] = rng.Uniform();
    Eigen::VectorXd p = x;
    big.Project(p);
    BOOST_REQUIRE_LE(PNormSquared(Q, yy - p), PNormSquared(Q, yy - x) * (1.0 + 1e-12) + 1e-15);
    const Eigen::VectorXd c = x.cwiseMax(zero).cwiseMin(one);
    clamp_expands += PNormSquared(Q, yy - c) > PNormSquared(Q, yy - x);
  }
  BOOST_TEST_MESSAGE("clamp expanded the P-distance in " << clamp_expands << " of 2000 draws");
  BOOST_CHECK_GT(clamp_expands, 0);
}

BOOST_AUTO_TEST_CASE(rejects_bad_input) {
  const Eigen::MatrixXd indefinite = (Eigen::MatrixXd(2, 2) << 1.0, 2.0, 2.0, 1.0).finished();
  BOOST_CHECK_THROW(PNormBoxProjector(indefinite, Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1)),
                    std::invalid_argument);
  BOOST_CHECK_THROW(PNormBoxProjector(Eigen::MatrixXd::Identity(2, 2), Eigen::Vector2d(0, 2), Eigen::Vector2d(1, 1)),
                    std::invalid_argument);
  BOOST_CHECK_THROW(PNormBoxProjector(Eigen::MatrixXd::Identity(3, 3), Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1)),
                    std::invalid_argument);
}

BOOST_AUTO_TEST_SUITE_END()
