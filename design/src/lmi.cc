// The LMI modelling layer (include/rampart/design/lmi.h, docs/lmi-derivations.md).
#include "rampart/design/lmi.h"
#include "rampart/io/enum_names.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

namespace rampart::design {
namespace {

using Sparse = Eigen::SparseMatrix<double>;
using SparseRow = Eigen::SparseMatrix<double, Eigen::RowMajor>;

Sparse ToSparse(const Eigen::MatrixXd& m) { return m.sparseView(0.0, 0.0); }

Sparse SparseIdentity(int n) {
  Sparse s(n, n);
  s.setIdentity();
  return s;
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::logic_error("LMI layer: " + what);
}

/// One coefficient: coordinate (-1: constant), row, column, value.
struct Triplet {
  int coord;
  int row;
  int col;
  double value;
};

/// Calls emit(coord, unit_a, unit_b, basis_weight) for every unit entry of the basis
/// matrix of every coordinate of v (symmetric off-diagonal coordinates have two).
template <typename Emit>
void ForEachBasisUnit(const Variable& v, int offset, Emit&& emit) {
  if (v.pattern) {
    const bool symmetric = v.kind == VariableKind::kSymmetric;
    for (size_t k = 0; k < v.pattern->size(); ++k) {
      const auto [i, j] = (*v.pattern)[k];
      const int coord = offset + static_cast<int>(k);
      emit(coord, i, j);
      if (symmetric && i != j) emit(coord, j, i);
    }
    return;
  }
  switch (v.kind) {
    case VariableKind::kScalar:
      emit(offset, 0, 0);
      break;
    case VariableKind::kFull:
      for (int j = 0; j < v.cols; ++j)
        for (int i = 0; i < v.rows; ++i) emit(offset + j * v.rows + i, i, j);
      break;
    case VariableKind::kSymmetric:
      for (int j = 0; j < v.rows; ++j)
        for (int i = 0; i <= j; ++i) {
          const int coord = offset + j * (j + 1) / 2 + i;
          emit(coord, i, j);
          if (i != j) emit(coord, j, i);
        }
      break;
  }
}

/// Expands the expression into coefficient triplets (local row/col of the expression).
template <typename Sink>
void Expand(const AffineExpr& e, const std::vector<int>& offsets, Sink&& sink) {
  for (int c = 0; c < e.cols(); ++c)
    for (int r = 0; r < e.rows(); ++r)
      if (e.constant()(r, c) != 0.0) sink(-1, r, c, e.constant()(r, c));
  for (const AffineExpr::Term& t : e.terms()) {
    const int offset = offsets[t.var.id];
    switch (t.kind) {
      case AffineExpr::TermKind::kScalar: {
        for (int k = 0; k < t.left.outerSize(); ++k)
          for (Sparse::InnerIterator it(t.left, k); it; ++it)
            if (it.value() != 0.0) sink(offset, it.row(), it.col(), it.value());
        break;
      }
      case AffineExpr::TermKind::kTrace: {
        // <W, V> M: each coordinate contributes (sum of W over its basis units) * M.
        ForEachBasisUnit(t.var, offset, [&](int coord, int a, int b) {
          const double w = t.right.coeff(a, b);
          if (w == 0.0) return;
          for (int k = 0; k < t.left.outerSize(); ++k)
            for (Sparse::InnerIterator it(t.left, k); it; ++it)
              if (it.value() != 0.0) sink(coord, it.row(), it.col(), w * it.value());
        });
        break;
      }
      case AffineExpr::TermKind::kMatrix: {
        // K E_ab M = K(:, a) M(b, :);  K E_ab' M = K(:, b) M(a, :).
        const SparseRow right(t.right);
        ForEachBasisUnit(t.var, offset, [&](int coord, int a, int b) {
          if (t.transposed) std::swap(a, b);
          for (Sparse::InnerIterator li(t.left, a); li; ++li)
            for (SparseRow::InnerIterator ri(right, b); ri; ++ri) {
              const double v = li.value() * ri.value();
              if (v != 0.0) sink(coord, static_cast<int>(li.row()), static_cast<int>(ri.col()), v);
            }
        });
        break;
      }
    }
  }
}

/// Sorts and merges duplicate (coord, row, col) triplets; drops exact zeros.
void Merge(std::vector<Triplet>* t) {
  std::sort(t->begin(), t->end(), [](const Triplet& a, const Triplet& b) {
    if (a.coord != b.coord) return a.coord < b.coord;
    if (a.row != b.row) return a.row < b.row;
    return a.col < b.col;
  });
  std::vector<Triplet> out;
  out.reserve(t->size());
  for (const Triplet& x : *t) {
    if (!out.empty() && out.back().coord == x.coord && out.back().row == x.row &&
        out.back().col == x.col) {
      out.back().value += x.value;
    } else {
      out.push_back(x);
    }
  }
  out.erase(std::remove_if(out.begin(), out.end(), [](const Triplet& x) { return x.value == 0.0; }),
            out.end());
  *t = std::move(out);
}

}  // namespace

constexpr io::EnumName<VariableKind> kVariableKindNames[] = {
    {VariableKind::kSymmetric, "symmetric"}, {VariableKind::kFull, "full"}, {VariableKind::kScalar, "scalar"}};

std::string ToString(VariableKind kind) { return io::NameOf(kind, kVariableKindNames); }

int NumCoordinates(const Variable& v) {
  if (v.pattern) return static_cast<int>(v.pattern->size());
  switch (v.kind) {
    case VariableKind::kScalar: return 1;
    case VariableKind::kFull: return v.rows * v.cols;
    case VariableKind::kSymmetric: return v.rows * (v.rows + 1) / 2;
  }
  return 0;
}

// ---------------------------------------------------------------- AffineExpr

AffineExpr::AffineExpr(int rows, int cols)
    : rows_(rows), cols_(cols), constant_(Eigen::MatrixXd::Zero(rows, cols)) {}

AffineExpr::AffineExpr(const Variable& v) : AffineExpr(v.rows, v.cols) {
  Require(v.id >= 0, "use of an undeclared variable");
  Term t;
  t.var = v;
  if (v.is_scalar()) {
    t.kind = TermKind::kScalar;
    t.left = SparseIdentity(1);
  } else {
    t.kind = TermKind::kMatrix;
    t.left = SparseIdentity(v.rows);
    t.right = SparseIdentity(v.cols);
  }
  terms_.push_back(std::move(t));
}

AffineExpr AffineExpr::Constant(const Eigen::MatrixXd& value) {
  AffineExpr e(static_cast<int>(value.rows()), static_cast<int>(value.cols()));
  e.constant_ = value;
  return e;
}

AffineExpr AffineExpr::Identity(int n, double scale) {
  return Constant(scale * Eigen::MatrixXd::Identity(n, n));
}

AffineExpr AffineExpr::ScalarTimes(const Variable& s, const Eigen::MatrixXd& m) {
  Require(s.is_scalar(), "ScalarTimes needs a scalar variable");
  AffineExpr e(static_cast<int>(m.rows()), static_cast<int>(m.cols()));
  Term t;
  t.kind = TermKind::kScalar;
  t.var = s;
  t.left = ToSparse(m);
  e.terms_.push_back(std::move(t));
  return e;
}

AffineExpr AffineExpr::TraceTimes(const Variable& v, const Eigen::MatrixXd& w,
                                  const Eigen::MatrixXd& m) {
  Require(w.rows() == v.rows && w.cols() == v.cols, "TraceTimes: W must have the shape of V");
  AffineExpr e(static_cast<int>(m.rows()), static_cast<int>(m.cols()));
  Term t;
  t.kind = TermKind::kTrace;
  t.var = v;
  t.left = ToSparse(m);
  t.right = ToSparse(w);
  e.terms_.push_back(std::move(t));
  return e;
}

AffineExpr AffineExpr::Transpose() const {
  AffineExpr e(cols_, rows_);
  e.constant_ = constant_.transpose();
  for (const Term& t : terms_) {
    Term u = t;
    if (t.kind == TermKind::kMatrix) {
      // (K op(V) M)' = M' op(V)' K'.
      u.left = Sparse(t.right.transpose());
      u.right = Sparse(t.left.transpose());
      u.transposed = !t.transposed;
    } else {
      u.left = Sparse(t.left.transpose());
    }
    e.terms_.push_back(std::move(u));
  }
  return e;
}

AffineExpr& AffineExpr::operator+=(const AffineExpr& other) {
  Require(rows_ == other.rows_ && cols_ == other.cols_,
          fmt::format("adding a {}x{} to a {}x{} expression", other.rows_, other.cols_, rows_, cols_));
  constant_ += other.constant_;
  terms_.insert(terms_.end(), other.terms_.begin(), other.terms_.end());
  return *this;
}

AffineExpr& AffineExpr::operator-=(const AffineExpr& other) {
  AffineExpr neg = other;
  neg *= -1.0;
  return *this += neg;
}

AffineExpr& AffineExpr::operator*=(double scale) {
  constant_ *= scale;
  for (Term& t : terms_) t.left *= scale;
  return *this;
}

AffineExpr AffineExpr::LeftMultiply(const Eigen::MatrixXd& k) const {
  Require(k.cols() == rows_, fmt::format("left multiplying a {}x{} expression by a {}x{} matrix",
                                         rows_, cols_, k.rows(), k.cols()));
  AffineExpr e(static_cast<int>(k.rows()), cols_);
  e.constant_ = k * constant_;
  const Sparse ks = ToSparse(k);
  for (const Term& t : terms_) {
    Term u = t;
    u.left = ks * t.left;
    e.terms_.push_back(std::move(u));
  }
  return e;
}

AffineExpr AffineExpr::RightMultiply(const Eigen::MatrixXd& m) const {
  Require(m.rows() == cols_, fmt::format("right multiplying a {}x{} expression by a {}x{} matrix",
                                         rows_, cols_, m.rows(), m.cols()));
  AffineExpr e(rows_, static_cast<int>(m.cols()));
  e.constant_ = constant_ * m;
  const Sparse ms = ToSparse(m);
  for (const Term& t : terms_) {
    Term u = t;
    if (t.kind == TermKind::kMatrix) {
      u.right = t.right * ms;
    } else {
      u.left = t.left * ms;
    }
    e.terms_.push_back(std::move(u));
  }
  return e;
}

AffineExpr AffineExpr::KroneckerScale(const Eigen::MatrixXd& m) const {
  Require(rows_ == 1 && cols_ == 1, "KroneckerScale needs a 1 x 1 expression");
  AffineExpr e(static_cast<int>(m.rows()), static_cast<int>(m.cols()));
  e.constant_ = constant_(0, 0) * m;
  const Sparse ms = ToSparse(m);
  for (const Term& t : terms_) {
    Term u = t;
    if (t.kind == TermKind::kMatrix) {
      Require(t.var.is_scalar() || (t.var.rows == 1 && t.var.cols == 1), "KroneckerScale of a matrix term");
      u.kind = TermKind::kScalar;
      u.left = (t.left.coeff(0, 0) * t.right.coeff(0, 0)) * ms;
      u.right = Sparse();
      u.transposed = false;
    } else {
      u.left = t.left.coeff(0, 0) * ms;
    }
    e.terms_.push_back(std::move(u));
  }
  return e;
}

AffineExpr operator+(AffineExpr a, const AffineExpr& b) { return a += b; }
AffineExpr operator-(AffineExpr a, const AffineExpr& b) { return a -= b; }
AffineExpr operator-(AffineExpr a) { return a *= -1.0; }
AffineExpr operator*(double scale, AffineExpr a) { return a *= scale; }
// A 1 x 1 expression times a matrix that does not conform is the scalar multiple.
AffineExpr operator*(const Eigen::MatrixXd& k, const AffineExpr& e) {
  if (e.rows() == 1 && e.cols() == 1 && k.cols() != 1) return e.KroneckerScale(k);
  return e.LeftMultiply(k);
}
AffineExpr operator*(const AffineExpr& e, const Eigen::MatrixXd& m) {
  if (e.rows() == 1 && e.cols() == 1 && m.rows() != 1) return e.KroneckerScale(m);
  return e.RightMultiply(m);
}
AffineExpr operator*(const Variable& v, const Eigen::MatrixXd& m) {
  if (v.is_scalar()) return AffineExpr::ScalarTimes(v, m);
  return AffineExpr(v).RightMultiply(m);
}
AffineExpr operator*(const Eigen::MatrixXd& k, const Variable& v) {
  if (v.is_scalar()) return AffineExpr::ScalarTimes(v, k);
  return AffineExpr(v).LeftMultiply(k);
}
AffineExpr operator*(double scale, const Variable& v) { return scale * AffineExpr(v); }
AffineExpr operator+(const Variable& a, const AffineExpr& b) { return AffineExpr(a) + b; }
AffineExpr operator-(const Variable& a, const AffineExpr& b) { return AffineExpr(a) - b; }
AffineExpr operator-(const Variable& v) { return -AffineExpr(v); }

// ---------------------------------------------------------------- BlockLmi

BlockLmi::BlockLmi(std::string name, std::vector<int> block_sizes)
    : name_(std::move(name)), sizes_(std::move(block_sizes)) {
  for (int s : sizes_) {
    Require(s >= 0, "negative block size");
    offsets_.push_back(size_);
    size_ += s;
  }
}

void BlockLmi::Set(int i, int j, const AffineExpr& e) {
  Require(i >= j && i < static_cast<int>(sizes_.size()) && j >= 0,
          fmt::format("{}: block ({}, {}) is not on or below the diagonal", name_, i, j));
  Require(e.rows() == sizes_[i] && e.cols() == sizes_[j],
          fmt::format("{}: block ({}, {}) must be {}x{}, got {}x{}", name_, i, j, sizes_[i], sizes_[j],
                      e.rows(), e.cols()));
  for (const Entry& x : entries_)
    Require(!(x.i == i && x.j == j), fmt::format("{}: block ({}, {}) set twice", name_, i, j));
  entries_.push_back({i, j, e});
}

void BlockLmi::AddToWhole(const AffineExpr& e) {
  Require(e.rows() == size_ && e.cols() == size_, name_ + ": AddToWhole needs a size() x size() expression");
  whole_.push_back(e);
}

// ---------------------------------------------------------------- LmiProgram

Variable LmiProgram::Add(const std::string& name, VariableKind kind, int rows, int cols) {
  Require(rows > 0 && cols > 0, "variable " + name + " has an empty shape");
  Variable v;
  v.id = static_cast<int>(variables_.size());
  v.kind = kind;
  v.rows = rows;
  v.cols = cols;
  return Register(name, v);
}

Variable LmiProgram::Register(const std::string& name, const Variable& v) {
  variables_.push_back(v);
  names_.push_back(name);
  offsets_.push_back(next_offset_);
  next_offset_ += NumCoordinates(v);
  return v;
}

Variable LmiProgram::AddSymmetric(const std::string& name, int n) {
  return Add(name, VariableKind::kSymmetric, n, n);
}
namespace {

/// Variable number `id` of shape rows x cols whose free entries are `entries`, sorted and
/// checked: no repeats, none empty, each accepted by `in_shape` (else "`name`: pattern
/// entry (i, j) `not_in_shape`").
template <class InShape>
Variable PatternVariable(const std::string& name, int id, VariableKind kind, int rows, int cols,
                         std::vector<std::pair<int, int>> entries, const InShape& in_shape, const char* not_in_shape) {
  std::sort(entries.begin(), entries.end());
  for (size_t k = 0; k < entries.size(); ++k) {
    const auto [i, j] = entries[k];
    Require(in_shape(i, j), fmt::format("{}: pattern entry ({}, {}) {}", name, i, j, not_in_shape));
    Require(k == 0 || entries[k - 1] != entries[k], fmt::format("{}: pattern entry ({}, {}) repeated", name, i, j));
  }
  Require(!entries.empty(), name + ": empty pattern");
  Variable v;
  v.id = id;
  v.kind = kind;
  v.rows = rows;
  v.cols = cols;
  v.pattern = std::make_shared<const std::vector<std::pair<int, int>>>(std::move(entries));
  return v;
}

}  // namespace

Variable LmiProgram::AddSymmetricPattern(const std::string& name, int n,
                                         std::vector<std::pair<int, int>> upper) {
  const auto upper_triangle = [n](int i, int j) { return 0 <= i && i <= j && j < n; };
  return Register(name, PatternVariable(name, static_cast<int>(variables_.size()), VariableKind::kSymmetric, n, n,
                                        std::move(upper), upper_triangle, "not in the upper triangle"));
}

Variable LmiProgram::AddFullPattern(const std::string& name, int rows, int cols,
                                    std::vector<std::pair<int, int>> entries) {
  const auto in_range = [rows, cols](int i, int j) { return 0 <= i && i < rows && 0 <= j && j < cols; };
  return Register(name, PatternVariable(name, static_cast<int>(variables_.size()), VariableKind::kFull, rows, cols,
                                        std::move(entries), in_range, "out of range"));
}

Variable LmiProgram::AddFull(const std::string& name, int rows, int cols) {
  return Add(name, VariableKind::kFull, rows, cols);
}
Variable LmiProgram::AddScalar(const std::string& name) { return Add(name, VariableKind::kScalar, 1, 1); }

void LmiProgram::AddLmi(BlockLmi lmi) { lmis_.push_back(std::move(lmi)); }

void LmiProgram::AddNonnegative(const Variable& s) {
  Require(s.is_scalar(), "AddNonnegative needs a scalar variable");
  nonnegative_.push_back(s);
}

void LmiProgram::AddObjective(const Variable& s, double weight) {
  Require(s.is_scalar(), "AddObjective needs a scalar variable");
  objective_.emplace_back(s, weight);
}

void LmiProgram::AddTraceObjective(const Variable& v, const Eigen::MatrixXd& w) {
  Require(w.rows() == v.rows && w.cols() == v.cols, "AddTraceObjective: W must have the shape of V");
  trace_objective_.emplace_back(v, w);
}

int LmiProgram::num_coordinates() const { return next_offset_; }

CompiledLmiProgram LmiProgram::Compile() const {
  CompiledLmiProgram out;
  out.variables = variables_;
  out.variable_names = names_;
  out.variable_offsets = offsets_;
  sdp::Problem& p = out.problem;
  const int m = next_offset_;
  p.c = Eigen::VectorXd::Zero(m);
  for (const auto& [s, w] : objective_) p.c(offsets_[s.id]) += w;
  for (const auto& [v, w] : trace_objective_)
    ForEachBasisUnit(v, offsets_[v.id], [&, &w = w](int coord, int a, int b) { p.c(coord) += w(a, b); });
  p.constraint_matrices.assign(m + 1, {});

  auto emit_block = [&](int block, std::vector<Triplet>& t) {
    Merge(&t);
    for (const Triplet& x : t) {
      // G_k -> F_k = -G_k (k >= 1), G_0 -> F_0 = G_0.
      const int matno = x.coord + 1;
      const double value = x.coord < 0 ? x.value : -x.value;
      p.constraint_matrices[matno].push_back({block, x.row, x.col, value});
    }
  };

  for (const BlockLmi& lmi : lmis_) {
    const int block = static_cast<int>(p.blocks.size());
    p.blocks.push_back({sdp::BlockType::kSymmetric, lmi.size()});
    out.block_names.push_back(lmi.name());
    std::vector<Triplet> sym;   // upper triangle, diagonal blocks counted twice off the diagonal
    std::vector<Triplet> lower; // blocks strictly below the diagonal, stored transposed
    std::vector<Triplet> anti;  // antisymmetric part of the diagonal blocks (must vanish)
    auto add_diagonal_type = [&](int offset) {
      return [&sym, &anti, offset](int coord, int r, int c, double v) {
        const int R = offset + r, C = offset + c;
        if (R == C) {
          sym.push_back({coord, R, C, 2.0 * v});
        } else if (R < C) {
          sym.push_back({coord, R, C, v});
          anti.push_back({coord, R, C, v});
        } else {
          sym.push_back({coord, C, R, v});
          anti.push_back({coord, C, R, -v});
        }
      };
    };
    for (const BlockLmi::Entry& e : lmi.entries()) {
      if (e.i == e.j) {
        Expand(e.expr, offsets_, add_diagonal_type(lmi.offset(e.i)));
      } else {
        const int ri = lmi.offset(e.i), cj = lmi.offset(e.j);
        Expand(e.expr, offsets_, [&](int coord, int r, int c, double v) {
          lower.push_back({coord, cj + c, ri + r, v});  // (ri + r) > (cj + c): store transposed
        });
      }
    }
    for (const AffineExpr& w : lmi.whole()) Expand(w, offsets_, add_diagonal_type(0));
    Merge(&anti);
    Merge(&sym);
    double scale = 0.0;
    for (const Triplet& x : sym) scale = std::max(scale, std::abs(x.value));
    for (const Triplet& x : anti)
      Require(std::abs(x.value) <= 1e-12 * std::max(1.0, scale),
              fmt::format("{}: a diagonal block is not symmetric at ({}, {}) (coordinate {})", lmi.name(),
                          x.row + 1, x.col + 1, x.coord + 1));
    for (Triplet& x : sym) x.value *= 0.5;
    sym.insert(sym.end(), lower.begin(), lower.end());
    emit_block(block, sym);
  }

  if (!nonnegative_.empty()) {
    const int block = static_cast<int>(p.blocks.size());
    p.blocks.push_back({sdp::BlockType::kDiagonal, static_cast<int>(nonnegative_.size())});
    out.block_names.push_back("sign constraints");
    std::vector<Triplet> t;
    for (int k = 0; k < static_cast<int>(nonnegative_.size()); ++k)
      t.push_back({offsets_[nonnegative_[k].id], k, k, -1.0});  // G = -s <= 0
    emit_block(block, t);
  }
  return out;
}

// ---------------------------------------------------------------- CompiledLmiProgram

Eigen::MatrixXd CompiledLmiProgram::Value(const Variable& v,
                                          const Eigen::Ref<const Eigen::VectorXd>& x) const {
  Eigen::MatrixXd value = Eigen::MatrixXd::Zero(v.rows, v.cols);
  ForEachBasisUnit(v, variable_offsets.at(v.id), [&](int coord, int a, int b) { value(a, b) = x(coord); });
  return value;
}

void CompiledLmiProgram::SetValue(const Variable& v, const Eigen::Ref<const Eigen::MatrixXd>& value,
                                  Eigen::Ref<Eigen::VectorXd> x) const {
  ForEachBasisUnit(v, variable_offsets.at(v.id), [&](int coord, int a, int b) {
    if (a <= b || v.kind != VariableKind::kSymmetric) x(coord) = value(a, b);
  });
}

Eigen::SparseMatrix<double> CompiledLmiProgram::LmiValueSparse(
    int block, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const sdp::BlockStructure& bs = problem.blocks.at(block);
  std::vector<Eigen::Triplet<double>> t;
  for (int k = 0; k < static_cast<int>(problem.constraint_matrices.size()); ++k) {
    const double scale = k == 0 ? 1.0 : -x(k - 1);  // G = F_0 - sum_k F_k x_k
    if (scale == 0.0) continue;
    for (const sdp::Entry& e : problem.constraint_matrices[k]) {
      if (e.block != block) continue;
      t.emplace_back(e.row, e.col, scale * e.value);
      if (e.row != e.col) t.emplace_back(e.col, e.row, scale * e.value);
    }
  }
  Eigen::SparseMatrix<double> g(bs.size, bs.size);
  g.setFromTriplets(t.begin(), t.end());
  return g;
}

Eigen::MatrixXd CompiledLmiProgram::LmiValue(int block, const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const sdp::BlockStructure& bs = problem.blocks.at(block);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(bs.size, bs.size);
  for (int k = 0; k < static_cast<int>(problem.constraint_matrices.size()); ++k) {
    const double scale = k == 0 ? 1.0 : -x(k - 1);  // G = F_0 - sum_k F_k x_k
    if (scale == 0.0) continue;
    for (const sdp::Entry& e : problem.constraint_matrices[k]) {
      if (e.block != block) continue;
      g(e.row, e.col) += scale * e.value;
      if (e.row != e.col) g(e.col, e.row) += scale * e.value;
    }
  }
  return g;
}

}  // namespace rampart::design
