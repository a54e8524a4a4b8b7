// Schur complement formation and factorisation (schur.h, docs/sdp-solver.md).
#include "schur.h"

#include "supernodal.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rampart::sdp::internal {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// With E the entries of the parts paired with a column part of |S| distinct rows, the
// short dot products cost ~|S| E multiply-adds, the GEMM n^2 |S| vectorised ones
// (counted at a quarter) plus E.
bool GemmPays(size_t row_set_size, long long entries, int n) {
  const double s = static_cast<double>(row_set_size);
  const double e = static_cast<double>(entries);
  return s > 1 && s * e > 0.25 * n * n * s + e;
}

// The cost model of GemmPays for the parts of `blk` paired in `order`: each column part
// against the parts before it and itself.
double PairingCost(const ConstraintStructure::DenseBlock& blk, const std::vector<int>& order,
                   std::vector<char>* gemm) {
  const double n = blk.n;
  long long entries = 0;
  double cost = 0.0;
  gemm->resize(order.size());
  for (size_t q = 0; q < order.size(); ++q) {
    const ConstraintStructure::DenseBlockPart& part = blk.parts[order[q]];
    entries += static_cast<long long>(part.rows.size());
    const double s = static_cast<double>(part.row_set.size());
    (*gemm)[q] = GemmPays(part.row_set.size(), entries, blk.n);
    cost += (*gemm)[q] ? 0.25 * n * n * s + static_cast<double>(entries) : s * static_cast<double>(entries);
  }
  return cost;
}

// Sets each part's `gemm_path` (the constraint order's choice, the sparse path's) and pairs
// the parts by ascending entry count only where that at least halves the modelled cost (a
// few dense constraints among many sparse ones); elsewhere the constraint order, which
// forms M exactly as the sparse path does.
void ChooseDenseOrder(ConstraintStructure::DenseBlock* blk) {
  const int num_parts = static_cast<int>(blk->parts.size());
  std::vector<int> natural(num_parts);
  for (int p = 0; p < num_parts; ++p) natural[p] = p;
  std::vector<int> sorted = natural;
  std::stable_sort(sorted.begin(), sorted.end(), [blk](int a, int b) {
    return blk->parts[a].values.size() < blk->parts[b].values.size();
  });
  std::vector<char> natural_gemm, sorted_gemm;
  const double natural_cost = PairingCost(*blk, natural, &natural_gemm);
  const double sorted_cost = PairingCost(*blk, sorted, &sorted_gemm);
  for (int p = 0; p < num_parts; ++p) blk->parts[p].gemm_path = natural_gemm[p] != 0;
  if (sorted_cost < 0.5 * natural_cost) {
    blk->by_entries = std::move(sorted);
    blk->by_entries_gemm = std::move(sorted_gemm);
  } else {
    blk->by_entries = std::move(natural);
    blk->by_entries_gemm = std::move(natural_gemm);
  }
}

}  // namespace

ConstraintStructure::ConstraintStructure(const Problem& problem) {
  const int m = problem.num_variables();
  const int nb = static_cast<int>(problem.blocks.size());
  std::vector<int> dense_index(nb, -1), diagonal_index(nb, -1);
  for (int b = 0; b < nb; ++b) {
    if (problem.blocks[b].type == BlockType::kSymmetric) {
      dense_index[b] = static_cast<int>(dense_blocks.size());
      DenseBlock blk;
      blk.block = b;
      blk.n = problem.blocks[b].size;
      dense_blocks.push_back(std::move(blk));
    } else {
      diagonal_index[b] = static_cast<int>(diagonal_blocks.size());
      DiagonalBlock d;
      d.block = b;
      d.n = problem.blocks[b].size;
      d.by_coordinate.resize(d.n);
      diagonal_blocks.push_back(std::move(d));
    }
  }
  occurrences.resize(m);
  std::vector<int> part_of_block(nb, -1);
  for (int j = 0; j < m; ++j) {
    std::fill(part_of_block.begin(), part_of_block.end(), -1);
    for (const Entry& e : problem.constraint_matrices[j + 1]) {
      if (e.value == 0.0) continue;
      if (dense_index[e.block] >= 0) {
        DenseBlock& blk = dense_blocks[dense_index[e.block]];
        if (part_of_block[e.block] < 0) {
          part_of_block[e.block] = static_cast<int>(blk.parts.size());
          blk.parts.push_back(DenseBlockPart{});
          blk.parts.back().constraint = j;
          occurrences[j].dense.emplace_back(dense_index[e.block], part_of_block[e.block]);
        }
        DenseBlockPart& part = blk.parts[part_of_block[e.block]];
        part.rows.push_back(e.row);
        part.cols.push_back(e.col);
        part.values.push_back(e.value);
        if (e.row != e.col) {
          part.rows.push_back(e.col);
          part.cols.push_back(e.row);
          part.values.push_back(e.value);
        }
      } else {
        const int d = diagonal_index[e.block];
        diagonal_blocks[d].by_coordinate[e.row].emplace_back(j, e.value);
        occurrences[j].diagonal.emplace_back(d, e.row, e.value);
      }
    }
  }
  // Row sets and the GEMM/sparse choice (GemmPays), over the parts q <= p in constraint
  // order (the sparse path's columns) and in the dense path's order by entries.
  for (DenseBlock& blk : dense_blocks) {
    for (DenseBlockPart& part : blk.parts) {
      part.row_set = part.rows;
      std::sort(part.row_set.begin(), part.row_set.end());
      part.row_set.erase(std::unique(part.row_set.begin(), part.row_set.end()),
                         part.row_set.end());
      part.row_pos.resize(part.rows.size());
      for (size_t e = 0; e < part.rows.size(); ++e) {
        part.row_pos[e] = static_cast<int>(
            std::lower_bound(part.row_set.begin(), part.row_set.end(), part.rows[e]) -
            part.row_set.begin());
      }
    }
    ChooseDenseOrder(&blk);
  }
  // Upper pattern of M.
  column_start.assign(m + 1, 0);
  std::vector<int> marker(m, -1), column;
  for (int j = 0; j < m; ++j) {
    column.clear();
    auto add = [&](int i) {
      if (marker[i] != j) {
        marker[i] = j;
        column.push_back(i);
      }
    };
    add(j);
    for (auto [db, p] : occurrences[j].dense) {
      for (int q = 0; q <= p; ++q) add(dense_blocks[db].parts[q].constraint);
    }
    for (auto [d, k, v] : occurrences[j].diagonal) {
      for (auto [i, u] : diagonal_blocks[d].by_coordinate[k]) {
        if (i > j) break;
        add(i);
      }
    }
    std::sort(column.begin(), column.end());
    row_index.insert(row_index.end(), column.begin(), column.end());
    column_start[j + 1] = static_cast<int>(row_index.size());
  }
}

double ConstraintStructure::MDensity() const {
  const double m = static_cast<double>(occurrences.size());
  if (m == 0) return 1.0;
  return (2.0 * static_cast<double>(row_index.size()) - m) / (m * m);
}

namespace {

// M is sparse enough for the supernodal factorisation when a tenth of it is filled, or
// when a quarter of it is and the analysis predicts at most a quarter of the dense
// Cholesky's m^3 / 3 operations (the converted problems of the sparse path).
constexpr double kSparseDensity = 0.10, kAnalysedDensity = 0.25, kSparseFlopFraction = 0.25;

std::unique_ptr<SupernodalCholesky> MakeSupernodal(SchurFactorization requested, const ConstraintStructure& s,
                                                   int m, double density) {
  if (requested == SchurFactorization::kDenseCholesky) return nullptr;
  if (requested == SchurFactorization::kAutomatic && !(m >= 100 && density < kAnalysedDensity)) return nullptr;
  auto f = std::make_unique<SupernodalCholesky>(m, s.column_start, s.row_index);
  const double dense_flops = static_cast<double>(m) * m * m / 3.0;
  if (requested == SchurFactorization::kAutomatic && density >= kSparseDensity &&
      f->factor_flops() > kSparseFlopFraction * dense_flops) {
    return nullptr;
  }
  return f;
}

}  // namespace

// The dense factorisations are sized in place: LLT(Index) and LDLT(Index) leave their
// `m_info` uninitialised, so assigning a preallocated temporary would read it (UBSan).
SchurComplement::SchurComplement(const Problem& problem, SchurFactorization requested)
    : structure_(problem),
      m_(problem.num_variables()),
      density_(structure_.MDensity()),
      supernodal_(MakeSupernodal(requested, structure_, m_, density_)),
      used_(supernodal_ ? SchurFactorization::kSparseCholmod : SchurFactorization::kDenseCholesky),
      llt_(used_ == SchurFactorization::kDenseCholesky ? m_ : 0),
      ldlt_(used_ == SchurFactorization::kDenseCholesky ? m_ : 0) {
  if (used_ == SchurFactorization::kDenseCholesky) {
    M_ = MatrixXd::Zero(m_, m_);
  } else {
    values_.assign(structure_.row_index.size(), 0.0);
    column_ = VectorXd::Zero(m_);
  }
  original_diagonal_ = VectorXd::Zero(m_);
  rhs_copy_ = VectorXd::Zero(m_);
  residual_ = VectorXd::Zero(m_);
  for (const auto& blk : structure_.dense_blocks) {
    a_rows_.emplace_back(MatrixXd::Zero(blk.n, blk.n));
    t_rows_.emplace_back(MatrixXd::Zero(blk.n, blk.n));
    g_.emplace_back(MatrixXd::Zero(blk.n, blk.n));
    if (natural_order_.size() < blk.parts.size()) {
      const int first = static_cast<int>(natural_order_.size());
      natural_order_.resize(blk.parts.size());
      for (int q = first; q < static_cast<int>(natural_order_.size()); ++q) natural_order_[q] = q;
    }
  }
}

SchurComplement::~SchurComplement() = default;

// M_ij = tr(F_i A F_j B). For F_j's part of a symmetric block: T = (F_j B)(S_j, :) and
// AS = A(S_j, :) cost n nnz(F_j); then (A F_j B)(c, r) = AS(:, c) . T(:, r), and
// tr(F_i A F_j B) = sum_(r,c) F_i(r,c) G(c,r), for each part F_i it is paired with.
template <class Emit>
void SchurComplement::FormPart(int db, int p, bool gemm, const int* pairs, int count,
                               const BlockMatrix& A, const BlockMatrix& B, Emit emit) {
  const ConstraintStructure::DenseBlock& blk = structure_.dense_blocks[db];
  const ConstraintStructure::DenseBlockPart& pj = blk.parts[p];
  const MatrixXd& Ab = A.blocks[blk.block];
  const MatrixXd& Bb = B.blocks[blk.block];
  const int s = static_cast<int>(pj.row_set.size());
  auto T = t_rows_[db].topRows(s);
  auto AS = a_rows_[db].topRows(s);
  T.setZero();
  for (size_t e = 0; e < pj.values.size(); ++e) {
    T.row(pj.row_pos[e]).noalias() += pj.values[e] * Bb.col(pj.cols[e]).transpose();
  }
  for (int q = 0; q < s; ++q) AS.row(q) = Ab.col(pj.row_set[q]).transpose();
  if (gemm) {
    MatrixXd& G = g_[db];
    G.noalias() = AS.transpose() * T;
    for (int q = 0; q < count; ++q) {
      const ConstraintStructure::DenseBlockPart& pi = blk.parts[pairs[q]];
      double sum = 0.0;
      for (size_t e = 0; e < pi.values.size(); ++e) sum += pi.values[e] * G(pi.cols[e], pi.rows[e]);
      emit(pi.constraint, sum);
    }
  } else {
    for (int q = 0; q < count; ++q) {
      const ConstraintStructure::DenseBlockPart& pi = blk.parts[pairs[q]];
      double sum = 0.0;
      for (size_t e = 0; e < pi.values.size(); ++e) {
        sum += pi.values[e] * AS.col(pi.cols[e]).dot(T.col(pi.rows[e]));
      }
      emit(pi.constraint, sum);
    }
  }
}

template <class Emit>
void SchurComplement::FormDiagonal(int j, const BlockMatrix& A, const BlockMatrix& B, Emit emit) {
  for (auto [d, k, v] : structure_.occurrences[j].diagonal) {
    const ConstraintStructure::DiagonalBlock& blk = structure_.diagonal_blocks[d];
    const double w = v * A.blocks[blk.block](k, 0) * B.blocks[blk.block](k, 0);
    for (auto [i, u] : blk.by_coordinate[k]) {
      if (i > j) break;
      emit(i, u * w);
    }
  }
}

// The dense path pairs the parts of a block in the order of their entry counts, so a
// dense F_j (gpp's all-ones constraint) is formed once against every sparser part by one
// GEMM, instead of each sparse column visiting its n^2 entries with short dot products.
void SchurComplement::FormDense(const BlockMatrix& A, const BlockMatrix& B) {
  M_.triangularView<Eigen::Upper>().setZero();
  for (int db = 0; db < static_cast<int>(structure_.dense_blocks.size()); ++db) {
    const ConstraintStructure::DenseBlock& blk = structure_.dense_blocks[db];
    for (int q = 0; q < static_cast<int>(blk.by_entries.size()); ++q) {
      const int j = blk.parts[blk.by_entries[q]].constraint;
      FormPart(db, blk.by_entries[q], blk.by_entries_gemm[q] != 0, blk.by_entries.data(), q + 1, A, B,
               [this, j](int i, double v) { M_(std::min(i, j), std::max(i, j)) += v; });
    }
  }
  for (int j = 0; j < m_; ++j) {
    FormDiagonal(j, A, B, [this, j](int i, double v) { M_(i, j) += v; });
  }
}

// The sparse path forms M column by column (rows i <= j), scattered into the pattern.
void SchurComplement::Form(const BlockMatrix& A, const BlockMatrix& B) {
  if (used_ == SchurFactorization::kDenseCholesky) {
    FormDense(A, B);
    return;
  }
  for (int j = 0; j < m_; ++j) {
    for (auto [db, p] : structure_.occurrences[j].dense) {
      FormPart(db, p, structure_.dense_blocks[db].parts[p].gemm_path, natural_order_.data(), p + 1, A, B,
               [this](int i, double v) { column_[i] += v; });
    }
    FormDiagonal(j, A, B, [this](int i, double v) { column_[i] += v; });
    for (int t = structure_.column_start[j]; t < structure_.column_start[j + 1]; ++t) {
      const int i = structure_.row_index[t];
      values_[t] = column_[i];
      column_[i] = 0.0;
    }
  }
}

bool SchurComplement::Factor(int* retries) {
  const bool dense = used_ == SchurFactorization::kDenseCholesky;
  double max_diagonal = 0.0;
  for (int j = 0; j < m_; ++j) {
    const double djj = dense ? M_(j, j) : values_[structure_.column_start[j + 1] - 1];
    original_diagonal_[j] = djj;
    max_diagonal = std::max(max_diagonal, std::fabs(djj));
  }
  if (!(max_diagonal > 0.0) || !std::isfinite(max_diagonal)) max_diagonal = 1.0;
  double delta = 0.0;
  for (int attempt = 0;; ++attempt) {
    if (attempt > 0) {
      delta = attempt == 1 ? 1e-12 : delta * 100.0;
      if (delta > 1e-4) return false;
      ++*retries;
      for (int j = 0; j < m_; ++j) {
        // Relative to each row's own diagonal (a shift of the Jacobi-scaled M by delta I),
        // so rows with small diagonals are not swamped; an absolute shift only where the
        // diagonal is zero.
        const double djj = original_diagonal_[j];
        const double v = djj > 0.0 ? djj * (1.0 + delta) : djj * (1.0 + delta) + 1e-3 * delta * max_diagonal;
        if (dense) {
          M_(j, j) = v;
        } else {
          values_[structure_.column_start[j + 1] - 1] = v;
        }
      }
    }
    bool ok;
    if (dense) {
      use_ldlt_ = false;
      llt_.compute(M_);
      ok = llt_.info() == Eigen::Success;
      if (!ok && attempt == 0) {
        // Diagonal pivoting copes with the semidefinite M of degenerate problems
        // without perturbing it; accepted when the pivots are positive.
        ldlt_.compute(M_);
        ok = ldlt_.info() == Eigen::Success && (ldlt_.vectorD().array() > 0.0).all();
        use_ldlt_ = ok;
        if (ok) return true;
      }
    } else {
      ok = supernodal_->Factor(values_);
    }
    if (ok) {
      regularized_ = attempt > 0;
      if (regularized_) {
        // Keep the unregularised M for iterative refinement in Solve.
        for (int j = 0; j < m_; ++j) {
          if (dense) {
            M_(j, j) = original_diagonal_[j];
          } else {
            values_[structure_.column_start[j + 1] - 1] = original_diagonal_[j];
          }
        }
      }
      return true;
    }
  }
}

void SchurComplement::Multiply(const VectorXd& v, VectorXd* out) const {
  if (used_ == SchurFactorization::kDenseCholesky) {
    out->noalias() = M_.selfadjointView<Eigen::Upper>() * v;
    return;
  }
  out->setZero();
  for (int j = 0; j < m_; ++j) {
    for (int t = structure_.column_start[j]; t < structure_.column_start[j + 1]; ++t) {
      const int i = structure_.row_index[t];
      (*out)[i] += values_[t] * v[j];
      if (i != j) (*out)[j] += values_[t] * v[i];
    }
  }
}

void SchurComplement::SolveOnce(VectorXd* rhs) {
  if (used_ == SchurFactorization::kDenseCholesky) {
    if (use_ldlt_) {
      *rhs = ldlt_.solve(*rhs);
    } else {
      llt_.solveInPlace(*rhs);
    }
  } else {
    supernodal_->Solve(rhs->data());
  }
}

// Iterative refinement against the unregularised M: one or two steps recover the
// accuracy lost to rounding and to the regularisation of the factor.
void SchurComplement::Solve(VectorXd* rhs) {
  rhs_copy_ = *rhs;
  SolveOnce(rhs);
  double previous = std::numeric_limits<double>::infinity();
  for (int step = 0; step < 3; ++step) {
    Multiply(*rhs, &residual_);
    residual_ = rhs_copy_ - residual_;
    const double r = residual_.norm();
    if (!(r < 0.5 * previous) || r <= 1e-15 * rhs_copy_.norm()) break;
    previous = r;
    SolveOnce(&residual_);
    *rhs += residual_;
  }
}

}  // namespace rampart::sdp::internal
