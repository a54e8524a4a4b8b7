// Internal to rampart::design: small helpers several files of the library use, defined
// once (so that the files can also be compiled as one unit).
#pragma once

#include <Eigen/Eigenvalues>
#include <limits>

#include "rampart/model/actm.h"

namespace rampart::design::detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Node `node` of a min graph may use branch `branch` in `region` (empty lists allow all).
inline bool Allowed(const model::Region& region, int node, int branch) {
  return region.allowed.empty() || region.allowed[node].empty() || region.allowed[node][branch];
}

/// lambda_max of the symmetric part of m; -infinity for an empty matrix.
inline double MaxEigenvalue(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return -kInf;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (m + m.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}

}  // namespace rampart::design::detail
