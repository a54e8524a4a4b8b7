// Internal: the Schur complement M of the interior-point method and its factorisation
// (docs/sdp-solver.md, "Schur complement"). Not a public header.
//
// For scaling matrices A, B (block diagonal, symmetric positive definite) the solver
// needs   M_ij = tr(F_i A F_j B),  i, j = 1..m,
// with (A, B) = (X^-1, Y) for the HKM direction and (W^-1, W^-1) for NT. M is symmetric
// positive definite when the F_i are linearly independent.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/solver.h"

namespace rampart::sdp::internal {

/// The sparse structure of the F_i, built once from the problem (entries of zero value
/// are dropped).
struct ConstraintStructure {
  /// One F_j restricted to one symmetric block, both triangles listed ("full" list).
  struct DenseBlockPart {
    int constraint = 0;            ///< j in 0..m-1 (F_{j+1})
    std::vector<int> rows, cols;   ///< full symmetric entry list
    std::vector<double> values;
    std::vector<int> row_set;      ///< distinct rows S_j, sorted
    std::vector<int> row_pos;      ///< per entry: position of rows[e] in row_set
    bool gemm_path = false;        ///< form G = A F_j B densely (GEMM) when j is the column
  };
  struct DenseBlock {
    int block = 0;
    int n = 0;
    std::vector<DenseBlockPart> parts;  ///< sorted by constraint
    /// The dense path's pairing order: part indices by ascending entry count (ties by
    /// constraint) where that halves the modelled cost, else the constraint order.
    std::vector<int> by_entries;
    /// Per position of `by_entries`: GEMM or short dot products (the same cost rule as
    /// `gemm_path`, counted over the parts before it in this order).
    std::vector<char> by_entries_gemm;
  };
  struct DiagonalBlock {
    int block = 0;
    int n = 0;
    /// by_coordinate[k]: (constraint, value) of every F_j with a non-zero at k, sorted.
    std::vector<std::vector<std::pair<int, double>>> by_coordinate;
  };
  /// Per constraint j: where it appears.
  struct Occurrence {
    std::vector<std::pair<int, int>> dense;  ///< (index into dense_blocks, index into parts)
    /// (index into diagonal_blocks, coordinate, value)
    std::vector<std::tuple<int, int, double>> diagonal;
  };
  std::vector<DenseBlock> dense_blocks;
  std::vector<DiagonalBlock> diagonal_blocks;
  std::vector<Occurrence> occurrences;  ///< size m
  /// Upper-triangular pattern of M in compressed columns (rows i <= j of column j).
  std::vector<int> column_start, row_index;

  explicit ConstraintStructure(const Problem& problem);
  double MDensity() const;  ///< fraction of non-zeros of M (both triangles)
};

class SupernodalCholesky;

/// Forms and factors M. All workspaces are allocated in the constructor.
class SchurComplement {
 public:
  SchurComplement(const Problem& problem, SchurFactorization requested);
  ~SchurComplement();
  SchurComplement(const SchurComplement&) = delete;
  SchurComplement& operator=(const SchurComplement&) = delete;

  /// M_ij = tr(F_i A F_j B). A and B are indexed like problem.blocks (diagonal blocks as
  /// n x 1 columns).
  void Form(const BlockMatrix& A, const BlockMatrix& B);
  /// Cholesky of M; on failure (after the LDLT of a dense M) scales every positive
  /// diagonal entry by 1 + delta (others: + delta (|M_jj| + 1e-3 max diag M)) with
  /// delta = 1e-12, 1e-10, ... up to 1e-4 and retries. Returns false when every retry
  /// failed; `retries` counts them.
  bool Factor(int* retries);
  /// Solves M x = rhs with the last factorisation (in place), with up to three steps of
  /// iterative refinement against the unregularised M.
  void Solve(Eigen::VectorXd* rhs);
  /// Solves with the last factorisation only (no refinement): a fixed symmetric positive
  /// definite approximation of M^-1, the preconditioner of InteriorPoint::RefineDual's
  /// conjugate gradients.
  void ApplyFactorInverse(Eigen::VectorXd* rhs) { SolveOnce(rhs); }
  SchurFactorization used() const { return used_; }
  double density() const { return density_; }

 private:
  const ConstraintStructure structure_;
  const int m_;
  const double density_;
  // Sparse path: the supernodal factorisation (supernodal.h), null on the dense path.
  std::unique_ptr<SupernodalCholesky> supernodal_;
  const SchurFactorization used_;
  // Dense path.
  Eigen::MatrixXd M_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt_;
  Eigen::LDLT<Eigen::MatrixXd, Eigen::Upper> ldlt_;
  bool use_ldlt_ = false;
  // Sparse path: values of the upper pattern, scatter column.
  std::vector<double> values_;
  Eigen::VectorXd column_;
  // Per dense block workspaces: rows S of A (|S| x n), rows S of F_j B, and G (n x n).
  std::vector<Eigen::MatrixXd> a_rows_, t_rows_, g_;
  std::vector<int> natural_order_;  ///< 0, 1, 2, ...: the sparse path pairs parts q <= p
  Eigen::VectorXd original_diagonal_, rhs_copy_, residual_;
  bool regularized_ = false;
  // Adds tr(F_i A F_j B) for the part `p` of dense block `db` (F_j's column) and the
  // parts `pairs[0..count)` to `emit(i, value)`.
  template <class Emit>
  void FormPart(int db, int p, bool gemm, const int* pairs, int count, const BlockMatrix& A,
                const BlockMatrix& B, Emit emit);
  // Adds the diagonal blocks' tr(F_i A F_j B), i <= j, to `emit(i, value)`.
  template <class Emit>
  void FormDiagonal(int j, const BlockMatrix& A, const BlockMatrix& B, Emit emit);
  void FormDense(const BlockMatrix& A, const BlockMatrix& B);
  void SolveOnce(Eigen::VectorXd* rhs);
  void Multiply(const Eigen::VectorXd& v, Eigen::VectorXd* out) const;
};

}  // namespace rampart::sdp::internal
