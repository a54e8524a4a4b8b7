// Internal: the supernodal sparse Cholesky factorisation of the Schur complement
// (docs/sdp-solver.md, "Factorisation choice"). Not a public header.
//
// P M P' = L L' for a symmetric positive definite M given by its upper triangle in
// compressed columns. CHOLMOD's analysis gives the fill-reducing ordering P and the
// supernodes (with its relaxed amalgamation); the numeric factorisation and the solves are
// done here on the dense supernode blocks with Eigen's kernels (right-looking: factor a
// supernode's diagonal block, its rows below, then subtract its update from its ancestors).
// CHOLMOD's own numeric factorisation calls the system BLAS, which is the reference one on
// Debian unless another is installed, and is several times slower than Eigen's kernels.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace rampart::sdp::internal {

/// CHOLMOD's supernodal analysis of a symmetric pattern of order n (rows i <= j of column
/// j in compressed columns, the diagonal present): the factor of P A P' has the supernodes
/// k = 0..nsuper-1, each the (permuted) columns super[k]..super[k+1]-1 and the rows
/// rows[row_start[k]..row_start[k+1]) (its own columns first, in CHOLMOD's order).
struct SupernodalPattern {
  std::vector<int> super;      ///< nsuper + 1
  std::vector<int> row_start;  ///< nsuper + 1
  std::vector<int> rows;
  std::vector<int> perm;       ///< permuted index k is original index perm[k]
  double factor_flops = 0.0;   ///< CHOLMOD's operation count of the numeric factorisation
};

/// False when CHOLMOD's analysis fails. amd_only: AMD alone (else CHOLMOD's default
/// choice of orderings).
bool AnalyseSupernodal(int n, const std::vector<int>& column_start, const std::vector<int>& row_index,
                       bool amd_only, SupernodalPattern* pattern);

class SupernodalCholesky {
 public:
  /// Analyses the pattern (order m; rows i <= j of column j, each column sorted, the
  /// diagonal present). Throws std::runtime_error when CHOLMOD's analysis fails.
  SupernodalCholesky(int m, const std::vector<int>& column_start, const std::vector<int>& row_index);

  /// Floating-point operations of one numeric factorisation (CHOLMOD's estimate).
  double factor_flops() const { return factor_flops_; }
  /// Entries of L (with the supernodes' explicit zeros).
  long long factor_entries() const { return static_cast<long long>(lx_.size()); }

  /// Factors M with the values of the pattern (same order as row_index). False when a
  /// pivot is not positive (M is not numerically positive definite).
  bool Factor(const std::vector<double>& values);
  /// Solves M x = rhs in place with the last successful factorisation.
  void Solve(double* rhs);

 private:
  int m_;
  double factor_flops_ = 0.0;
  std::vector<int> super_;      ///< first (permuted) column of each supernode, nsuper + 1
  std::vector<int> row_start_;  ///< per supernode: its rows in rows_, nsuper + 1
  std::vector<int> rows_;       ///< per supernode: its own columns, then the rows below, sorted
  std::vector<long long> x_start_;  ///< per supernode: its nrows x ncols block in lx_ (column major)
  std::vector<int> super_of_;   ///< per permuted column: its supernode
  std::vector<int> perm_;       ///< permuted index k is original index perm_[k]
  std::vector<long long> destination_;  ///< per pattern entry: its place in lx_
  std::vector<double> lx_;
  std::vector<int> map_;        ///< scratch: row -> position in the target supernode
  Eigen::MatrixXd update_;      ///< scratch: the largest update block
  Eigen::VectorXd y_, t_;
};

}  // namespace rampart::sdp::internal
