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

ConstraintStructure::ConstraintStructure(const Problem& problem) {
  const int m = problem.num_variables();
  const int nb = static_cast<int>(problem.blocks.size());
  std::vector<int> dense_index(nb, -1), diagonal_index(nb, -1);
  for (int b = 0; b < nb; ++b) {
    if (problem.blocks[b].type == BlockType::kSymmetric) {
      dense_index[b] = static_cast<int>(dense_blocks.size());
      dense_blocks.push_back(DenseBlock{b, problem.blocks[b].size, {}});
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
  // Row sets and the GEMM/sparse choice. With E_p the number of entries of the parts
  // q <= p, the sparse path costs ~|S| E_p multiply-adds in short dot products, the
  // GEMM path n^2 |S| vectorised ones (counted at a quarter) plus E_p.
  for (DenseBlock& blk : dense_blocks) {
    long long entries_so_far = 0;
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
      entries_so_far += static_cast<long long>(part.rows.size());
      const double s = static_cast<double>(part.row_set.size());
      const double n = blk.n;
      part.gemm_path = s > 1 && s * entries_so_far > 0.25 * n * n * s + entries_so_far;
    }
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
  }
}

SchurComplement::~SchurComplement() = default;

// M_ij = tr(F_i A F_j B), column by column (rows i <= j). For column j and a symmetric
// block: T = (F_j B)(S_j, :) and AS = A(S_j, :) cost n nnz(F_j); then
// (A F_j B)(c, r) = AS(:, c) . T(:, r), and tr(F_i A F_j B) = sum_(r,c) F_i(r,c) G(c,r).
void SchurComplement::Form(const BlockMatrix& A, const BlockMatrix& B) {
  const bool dense = used_ == SchurFactorization::kDenseCholesky;
  for (int j = 0; j < m_; ++j) {
    double* col = dense ? M_.col(j).data() : column_.data();
    if (dense) M_.col(j).head(j + 1).setZero();
    for (auto [db, p] : structure_.occurrences[j].dense) {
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
      if (pj.gemm_path) {
        MatrixXd& G = g_[db];
        G.noalias() = AS.transpose() * T;
        for (int q = 0; q <= p; ++q) {
          const ConstraintStructure::DenseBlockPart& pi = blk.parts[q];
          double sum = 0.0;
          for (size_t e = 0; e < pi.values.size(); ++e) {
            sum += pi.values[e] * G(pi.cols[e], pi.rows[e]);
          }
          col[pi.constraint] += sum;
        }
      } else {
        for (int q = 0; q <= p; ++q) {
          const ConstraintStructure::DenseBlockPart& pi = blk.parts[q];
          double sum = 0.0;
          for (size_t e = 0; e < pi.values.size(); ++e) {
            sum += pi.values[e] * AS.col(pi.cols[e]).dot(T.col(pi.rows[e]));
          }
          col[pi.constraint] += sum;
        }
      }
    }
    for (auto [d, k, v] : structure_.occurrences[j].diagonal) {
      const ConstraintStructure::DiagonalBlock& blk = structure_.diagonal_blocks[d];
      const double w = v * A.blocks[blk.block](k, 0) * B.blocks[blk.block](k, 0);
      for (auto [i, u] : blk.by_coordinate[k]) {
        if (i > j) break;
        col[i] += u * w;
      }
    }
    if (!dense) {
      for (int t = structure_.column_start[j]; t < structure_.column_start[j + 1]; ++t) {
        const int i = structure_.row_index[t];
        values_[t] = column_[i];
        column_[i] = 0.0;
      }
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
