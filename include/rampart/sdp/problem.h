// SDPA standard form (docs/sdp-solver.md):
//   primal  min  c' x  s.t.  X = sum_i F_i x_i - F_0 >= 0
//   dual    max  tr(F_0 Y)  s.t.  tr(F_i Y) = c_i,  Y >= 0
// X and Y are block diagonal; a block is a dense symmetric block or a diagonal
// (LP) block. The x_i are free variables, the natural form for LMIs.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace rampart::sdp {

enum class BlockType { kSymmetric, kDiagonal };

struct BlockStructure {
  BlockType type = BlockType::kSymmetric;
  int size = 0;  ///< order of the block (number of diagonal entries for kDiagonal)
};

/// One entry of a symmetric coefficient matrix, upper triangle (row <= col), 0-based
/// inside its block. For diagonal blocks row == col.
struct Entry {
  int block = 0;
  int row = 0;
  int col = 0;
  double value = 0.0;
};

struct Problem {
  std::vector<BlockStructure> blocks;
  Eigen::VectorXd c;                        ///< size m
  /// constraint_matrices[0] is F_0, constraint_matrices[i] is F_i (i = 1..m).
  std::vector<std::vector<Entry>> constraint_matrices;

  int num_variables() const { return static_cast<int>(c.size()); }
  /// Structural checks (sizes, indices, upper triangle, finite values, no duplicates
  /// after merging). Returns false and fills `error` naming the offending item.
  bool IsValid(std::string* error) const;
};

/// Block-diagonal symmetric matrix: one dense matrix per block (diagonal blocks are
/// stored as a column vector of their diagonal).
struct BlockMatrix {
  std::vector<Eigen::MatrixXd> blocks;
};

}  // namespace rampart::sdp
