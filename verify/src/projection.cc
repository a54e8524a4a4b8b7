// Projection onto a box in the P-norm (include/rampart/verify/projection.h).
#include "rampart/verify/projection.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <fmt/format.h>

namespace rampart::verify {

PNormBoxProjector::PNormBoxProjector(const Eigen::Ref<const Eigen::MatrixXd>& P,
                                     const Eigen::Ref<const Eigen::VectorXd>& lower,
                                     const Eigen::Ref<const Eigen::VectorXd>& upper)
    : P_(P), lower_(lower), upper_(upper) {
  const long n = P.rows();
  if (P.cols() != n || lower.size() != n || upper.size() != n)
    throw std::invalid_argument(fmt::format("P-norm projection: P is {} x {}, box sizes {} and {}", P.rows(),
                                            P.cols(), lower.size(), upper.size()));
  for (long i = 0; i < n; ++i)
    if (!(lower[i] <= upper[i]))
      throw std::invalid_argument(fmt::format("P-norm projection: empty box in coordinate {}", i + 1));
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  if (Eigen::LLT<Eigen::MatrixXd>(P_).info() != Eigen::Success)
    throw std::invalid_argument("P-norm projection: P is not positive definite");
  p_scale_ = n > 0 ? P_.cwiseAbs().maxCoeff() : 0.0;
  block_.resize(n, n);
  xi_.resize(n);
  target_.resize(n);
  rhs_.resize(n);
  gradient_.resize(n);
  free_.resize(n);
  status_.resize(n);
}

bool PNormBoxProjector::Project(Eigen::Ref<Eigen::VectorXd> v) {
  const int n = size();
  last_iterations_ = 0;
  bool inside = true;
  for (int i = 0; i < n && inside; ++i) inside = v[i] >= lower_[i] && v[i] <= upper_[i];
  if (inside) return false;
  xi_ = v;
  // Start from the clamp: a feasible point whose active set is the clamped coordinates.
  for (int i = 0; i < n; ++i) {
    if (xi_[i] < lower_[i]) {
      v[i] = lower_[i];
      status_[i] = -1;
    } else if (xi_[i] > upper_[i]) {
      v[i] = upper_[i];
      status_[i] = 1;
    } else {
      status_[i] = 0;
    }
  }
  const int max_iterations = 10 * n + 10;
  for (int it = 0; it < max_iterations; ++it) {
    ++last_iterations_;
    int f = 0;
    for (int i = 0; i < n; ++i)
      if (status_[i] == 0) free_[f++] = i;
    if (f > 0) {
      // Minimiser over the free coordinates with the others fixed:
      // P_FF (t_F - xi_F) = -P_FA (v_A - xi_A).
      for (int a = 0; a < f; ++a) {
        const int i = free_[a];
        double r = 0.0;
        for (int j = 0; j < n; ++j)
          if (status_[j] != 0) r -= P_(i, j) * (v[j] - xi_[j]);
        rhs_[a] = r;
        for (int b = 0; b < f; ++b) block_(a, b) = P_(i, free_[b]);
      }
      Eigen::Ref<Eigen::MatrixXd> block = block_.topLeftCorner(f, f);
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(block);  // in place, no allocation
      auto d = rhs_.head(f);
      llt.solveInPlace(d);
      // Step from v_F towards the minimiser, stopped by the first bound it meets.
      double step = 1.0;
      int blocking = -1, blocking_status = 0;
      for (int a = 0; a < f; ++a) {
        const int i = free_[a];
        const double t = xi_[i] + d[a];
        target_[a] = t;
        const double dir = t - v[i];
        if (t < lower_[i] && dir < 0.0) {
          const double s = (lower_[i] - v[i]) / dir;
          if (s < step) step = s, blocking = i, blocking_status = -1;
        } else if (t > upper_[i] && dir > 0.0) {
          const double s = (upper_[i] - v[i]) / dir;
          if (s < step) step = s, blocking = i, blocking_status = 1;
        }
      }
      step = std::max(step, 0.0);
      for (int a = 0; a < f; ++a) {
        const int i = free_[a];
        v[i] = std::clamp(v[i] + step * (target_[a] - v[i]), lower_[i], upper_[i]);
      }
      if (blocking >= 0) {
        v[blocking] = blocking_status < 0 ? lower_[blocking] : upper_[blocking];
        status_[blocking] = blocking_status;
        continue;
      }
    }
    // At the minimiser for this active set: the KKT multipliers of the fixed
    // coordinates are g_i (at a lower bound) and -g_i (at an upper bound), g = P (v - xi).
    target_ = v - xi_;
    gradient_.noalias() = P_ * target_;
    const double tol = 1e-13 * p_scale_ * target_.lpNorm<1>();
    int release = -1;
    double worst = -tol;
    for (int i = 0; i < n; ++i) {
      if (status_[i] == 0) continue;
      const double multiplier = status_[i] < 0 ? gradient_[i] : -gradient_[i];
      if (multiplier < worst) worst = multiplier, release = i;
    }
    if (release < 0) return true;
    status_[release] = 0;
  }
  return true;  // iteration cap (not met in the tests): v is feasible and no farther than the clamp
}

}  // namespace rampart::verify
