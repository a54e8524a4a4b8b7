// Definiteness tests of large sparse symmetric matrices by sparse Cholesky (CHOLMOD),
// for the certificate recheck of large gain files (docs/lmi-derivations.md,
// "Structured formulations"). Internal to rampart::design.
#pragma once

#include <Eigen/SparseCore>

namespace rampart::design {

/// True when the symmetric matrix `a` (both triangles stored) is positive definite: its
/// supernodal Cholesky factorization (CHOLMOD) completes.
bool IsPositiveDefinite(const Eigen::SparseMatrix<double>& a);

/// lambda_min(a) lies in [lower, upper]. `lower_is_proved` is false when a - lower I is
/// not positive definite (then nothing below `upper` was proved).
struct EigenvalueBracket {
  double lower = 0.0;
  double upper = 0.0;
  bool lower_is_proved = false;
};

/// Bisection on "a - t I is positive definite" between t = lower (tested first) and
/// t = min_i a_ii (never below lambda_min), `steps` factorizations after the first.
EigenvalueBracket BracketMinEigenvalue(const Eigen::SparseMatrix<double>& a, double lower, int steps);

}  // namespace rampart::design
