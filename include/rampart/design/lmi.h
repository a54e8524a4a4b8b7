// A small typed LMI modelling layer (docs/lmi-derivations.md, "The LMI layer").
//
// Declare matrix variables (symmetric, full, scalar), build affine matrix
// expressions from them (sums of  K * V * M,  K * V' * M,  s * M,  tr(W V) * M  and
// constants), assemble block LMIs  G(x) <= 0  from their lower-triangle blocks (the
// upper triangle is the transpose, the `*` of the paper), and compile everything to
// the SDPA standard form of rampart::sdp::Problem:
//
//   the LMI  G(x) = G_0 + sum_k G_k x_k <= 0   becomes the block
//   X = sum_k F_k x_k - F_0 >= 0  with  F_k = -G_k,  F_0 = G_0,
//
// where x_k are the scalar coordinates of the variables (a symmetric n x n variable
// has n(n+1)/2 of them: V = sum_{i<=j} x_ij (e_i e_j' + e_j e_i') / (1 + [i==j])).
// Only nonzero coefficients are emitted, block by block.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "rampart/sdp/problem.h"

namespace rampart::design {

enum class VariableKind { kSymmetric, kFull, kScalar };
std::string ToString(VariableKind kind);

/// Handle to a variable of an LmiProgram (cheap to copy).
struct Variable {
  int id = -1;
  VariableKind kind = VariableKind::kScalar;
  int rows = 0;
  int cols = 0;
  /// A structured variable (docs/lmi-derivations.md, "Structured formulations"): only
  /// these entries are coordinates, every other entry is zero. Symmetric: entries (i, j)
  /// with i <= j, the mirror implied. Null: every entry is a coordinate.
  std::shared_ptr<const std::vector<std::pair<int, int>>> pattern;
  bool is_scalar() const { return kind == VariableKind::kScalar; }
};

/// A matrix-valued affine function of the variables, rows() x cols():
///   E = E_0 + sum_t K_t op(V_t) M_t + sum_s s * M_s + sum_r <W_r, V_r> M_r,
/// with <W, V> = tr(W' V) = sum_ab W_ab V_ab.
/// Dimension mismatches are programming errors and throw std::logic_error.
class AffineExpr {
 public:
  enum class TermKind { kMatrix, kScalar, kTrace };
  struct Term {
    TermKind kind = TermKind::kMatrix;
    Variable var;
    bool transposed = false;          ///< kMatrix: op(V) = V'
    Eigen::SparseMatrix<double> left; ///< kMatrix: K (rows x var rows);  kScalar/kTrace: M
    Eigen::SparseMatrix<double> right;///< kMatrix: M (var cols x cols);  kTrace: W (var rows x var cols)
  };

  AffineExpr() = default;
  /// The zero expression of the given size.
  AffineExpr(int rows, int cols);
  /// The variable itself (a 1 x 1 expression for a scalar).
  AffineExpr(const Variable& v);  // NOLINT: implicit on purpose, for readable LMIs.
  /// A constant.
  static AffineExpr Constant(const Eigen::MatrixXd& value);
  /// scale * I_n.
  static AffineExpr Identity(int n, double scale = 1.0);
  /// s * M for a scalar variable s.
  static AffineExpr ScalarTimes(const Variable& s, const Eigen::MatrixXd& m);
  /// <W, V> * M = tr(W' V) M (W has the shape of V), e.g. tr(P) I with W = I.
  static AffineExpr TraceTimes(const Variable& v, const Eigen::MatrixXd& w, const Eigen::MatrixXd& m);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  const Eigen::MatrixXd& constant() const { return constant_; }
  const std::vector<Term>& terms() const { return terms_; }

  AffineExpr Transpose() const;
  AffineExpr& operator+=(const AffineExpr& other);
  AffineExpr& operator-=(const AffineExpr& other);
  AffineExpr& operator*=(double scale);
  /// K * E and E * M.
  AffineExpr LeftMultiply(const Eigen::MatrixXd& k) const;
  AffineExpr RightMultiply(const Eigen::MatrixXd& m) const;
  /// For a 1 x 1 expression e (scalar terms only): the matrix expression e * M.
  AffineExpr KroneckerScale(const Eigen::MatrixXd& m) const;

 private:
  int rows_ = 0;
  int cols_ = 0;
  Eigen::MatrixXd constant_;
  std::vector<Term> terms_;
};

AffineExpr operator+(AffineExpr a, const AffineExpr& b);
AffineExpr operator-(AffineExpr a, const AffineExpr& b);
AffineExpr operator-(AffineExpr a);
AffineExpr operator*(double scale, AffineExpr a);
/// K * E and E * M; when E is 1 x 1 and K (M) does not conform, the scalar multiple E K.
AffineExpr operator*(const Eigen::MatrixXd& k, const AffineExpr& e);
AffineExpr operator*(const AffineExpr& e, const Eigen::MatrixXd& m);
/// Matrix variable times matrix (V M); for a scalar variable s: s * M.
AffineExpr operator*(const Variable& v, const Eigen::MatrixXd& m);
/// K V; for a scalar variable s: s * K.
AffineExpr operator*(const Eigen::MatrixXd& k, const Variable& v);
/// scale * V.
AffineExpr operator*(double scale, const Variable& v);
AffineExpr operator+(const Variable& a, const AffineExpr& b);
AffineExpr operator-(const Variable& a, const AffineExpr& b);
AffineExpr operator-(const Variable& v);

/// A symmetric block LMI  G(x) <= 0  with block rows of the given sizes. Set the
/// diagonal blocks and the blocks below the diagonal; a block above the diagonal is
/// the transpose of its mirror (the `*` fill). Unset blocks are zero. Diagonal blocks
/// must be symmetric expressions (checked at compile time).
class BlockLmi {
 public:
  BlockLmi(std::string name, std::vector<int> block_sizes);
  /// Sets block (i, j), i >= j, 0-based block indices.
  void Set(int i, int j, const AffineExpr& e);
  /// Adds `e` (size() x size()) to the whole matrix, e.g. a margin  delta * I.
  void AddToWhole(const AffineExpr& e);

  const std::string& name() const { return name_; }
  int size() const { return size_; }
  const std::vector<int>& block_sizes() const { return sizes_; }
  int offset(int i) const { return offsets_[i]; }
  /// The set blocks (i >= j) with their expressions.
  struct Entry {
    int i = 0, j = 0;
    AffineExpr expr;
  };
  const std::vector<Entry>& entries() const { return entries_; }
  const std::vector<AffineExpr>& whole() const { return whole_; }

 private:
  std::string name_;
  std::vector<int> sizes_;
  std::vector<int> offsets_;
  int size_ = 0;
  std::vector<Entry> entries_;
  std::vector<AffineExpr> whole_;
};

/// The compiled form of an LmiProgram.
struct CompiledLmiProgram {
  sdp::Problem problem;             ///< SDPA standard form (see the file comment)
  std::vector<std::string> block_names;  ///< one per SDP block
  /// First scalar coordinate of each variable, in declaration order.
  std::vector<int> variable_offsets;
  std::vector<Variable> variables;
  std::vector<std::string> variable_names;

  /// The value of `v` at the coordinates x (size problem.num_variables()).
  Eigen::MatrixXd Value(const Variable& v, const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Writes `value` (the shape of v) into the coordinates x; symmetric values use the upper triangle.
  void SetValue(const Variable& v, const Eigen::Ref<const Eigen::MatrixXd>& value,
                Eigen::Ref<Eigen::VectorXd> x) const;
  /// G(x) of SDP block b (the LMI reads G(x) <= 0; for the diagonal block of sign
  /// constraints, G = -diag(s)). Dense, symmetric.
  Eigen::MatrixXd LmiValue(int block, const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// The same G(x) as a sparse matrix (both triangles), for blocks too large to hold densely.
  Eigen::SparseMatrix<double> LmiValueSparse(int block, const Eigen::Ref<const Eigen::VectorXd>& x) const;
};

/// A set of variables, LMIs, sign constraints and a linear objective.
class LmiProgram {
 public:
  Variable AddSymmetric(const std::string& name, int n);
  Variable AddFull(const std::string& name, int rows, int cols);
  Variable AddScalar(const std::string& name);
  /// A symmetric n x n variable whose only nonzero entries are `upper` (i <= j, 0-based,
  /// no repeats) and their mirrors; a full rows x cols one whose only nonzeros are `entries`.
  /// Throws std::logic_error for an entry out of range, below the diagonal or repeated.
  Variable AddSymmetricPattern(const std::string& name, int n, std::vector<std::pair<int, int>> upper);
  Variable AddFullPattern(const std::string& name, int rows, int cols,
                          std::vector<std::pair<int, int>> entries);
  /// G(x) <= 0.
  void AddLmi(BlockLmi lmi);
  /// s >= 0 for a scalar variable (collected into one diagonal SDP block).
  void AddNonnegative(const Variable& s);
  /// Adds weight * s to the objective (minimised).
  void AddObjective(const Variable& s, double weight = 1.0);
  /// Adds <W, V> = tr(W' V) to the objective (W has the shape of V), e.g. tr(P).
  void AddTraceObjective(const Variable& v, const Eigen::MatrixXd& w);

  int num_variables() const { return static_cast<int>(variables_.size()); }
  int num_coordinates() const;
  const std::vector<BlockLmi>& lmis() const { return lmis_; }

  /// Compiles to the SDPA standard form; throws std::logic_error if a diagonal block
  /// is not symmetric (a bug in the formulation, not a user error).
  CompiledLmiProgram Compile() const;

 private:
  Variable Add(const std::string& name, VariableKind kind, int rows, int cols);
  Variable Register(const std::string& name, const Variable& v);
  std::vector<Variable> variables_;
  std::vector<std::string> names_;
  std::vector<int> offsets_;
  int next_offset_ = 0;
  std::vector<BlockLmi> lmis_;
  std::vector<Variable> nonnegative_;
  std::vector<std::pair<Variable, double>> objective_;
  std::vector<std::pair<Variable, Eigen::MatrixXd>> trace_objective_;
};

/// Number of scalar coordinates of a variable.
int NumCoordinates(const Variable& v);

}  // namespace rampart::design
