// Sparse Cholesky definiteness tests (design/src/sparse_check.h).
#include "sparse_check.h"

#include <Eigen/CholmodSupport>
#include <algorithm>
#include <cmath>

namespace rampart::design {

bool IsPositiveDefinite(const Eigen::SparseMatrix<double>& a) {
  if (a.rows() == 0) return true;
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt;
  // "Not positive definite" is an answer here (the bisection below expects half of them),
  // not a warning for stderr.
  llt.cholmod().print = 0;
  llt.compute(a);
  return llt.info() == Eigen::Success;
}

EigenvalueBracket BracketMinEigenvalue(const Eigen::SparseMatrix<double>& a, double lower, int steps) {
  EigenvalueBracket b;
  double min_diagonal = INFINITY;
  for (int i = 0; i < a.rows(); ++i) min_diagonal = std::min(min_diagonal, a.coeff(i, i));
  b.upper = min_diagonal;  // lambda_min <= min_i e_i' a e_i
  b.lower = lower;
  Eigen::SparseMatrix<double> identity(a.rows(), a.cols());
  identity.setIdentity();
  auto shifted_pd = [&](double t) { return IsPositiveDefinite(a - t * identity); };
  b.lower_is_proved = lower < b.upper && shifted_pd(lower);
  if (!b.lower_is_proved) return b;
  for (int k = 0; k < steps; ++k) {
    const double mid = 0.5 * (b.lower + b.upper);
    if (shifted_pd(mid)) {
      b.lower = mid;
    } else {
      b.upper = mid;
    }
  }
  return b;
}

}  // namespace rampart::design
