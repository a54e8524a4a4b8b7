// Supernodal sparse Cholesky of the Schur complement (supernodal.h, docs/sdp-solver.md
// "Factorisation choice").
#include "supernodal.h"

#include <suitesparse/cholmod.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <stdexcept>

namespace rampart::sdp::internal {

using Eigen::MatrixXd;

bool AnalyseSupernodal(int n, const std::vector<int>& column_start, const std::vector<int>& row_index,
                       bool amd_only, SupernodalPattern* pattern) {
  cholmod_common common;
  cholmod_start(&common);
  common.print = 0;
  common.error_handler = nullptr;
  common.supernodal = CHOLMOD_SUPERNODAL;
  if (amd_only) {
    common.nmethods = 1;
    common.method[0].ordering = CHOLMOD_AMD;
  }
  cholmod_sparse* a = cholmod_allocate_sparse(n, n, row_index.size(), 1, 1, 1, CHOLMOD_PATTERN, &common);
  cholmod_factor* l = nullptr;
  if (a != nullptr) {
    std::copy(column_start.begin(), column_start.end(), static_cast<int*>(a->p));
    std::copy(row_index.begin(), row_index.end(), static_cast<int*>(a->i));
    l = cholmod_analyze(a, &common);
  }
  const bool ok = l != nullptr && l->is_super;
  if (ok) {
    const int nsuper = static_cast<int>(l->nsuper);
    const int* super = static_cast<const int*>(l->super);
    const int* pi = static_cast<const int*>(l->pi);
    pattern->super.assign(super, super + nsuper + 1);
    pattern->row_start.assign(pi, pi + nsuper + 1);
    pattern->rows.assign(static_cast<const int*>(l->s), static_cast<const int*>(l->s) + pi[nsuper]);
    pattern->perm.assign(static_cast<const int*>(l->Perm), static_cast<const int*>(l->Perm) + n);
    pattern->factor_flops = common.fl;
  }
  cholmod_free_factor(&l, &common);
  cholmod_free_sparse(&a, &common);
  cholmod_finish(&common);
  return ok;
}

SupernodalCholesky::SupernodalCholesky(int m, const std::vector<int>& column_start,
                                       const std::vector<int>& row_index)
    : m_(m) {
  SupernodalPattern pattern;
  if (!AnalyseSupernodal(m, column_start, row_index, /*amd_only=*/false, &pattern)) {
    throw std::runtime_error("CHOLMOD: analysis of the Schur complement failed");
  }
  super_ = std::move(pattern.super);
  row_start_ = std::move(pattern.row_start);
  rows_ = std::move(pattern.rows);
  perm_ = std::move(pattern.perm);
  factor_flops_ = pattern.factor_flops;
  const int nsuper = static_cast<int>(super_.size()) - 1;
  super_of_.assign(m, 0);
  x_start_.assign(nsuper + 1, 0);
  int largest_update = 0;
  for (int k = 0; k < nsuper; ++k) {
    const int ncols = super_[k + 1] - super_[k];
    const int nrows = row_start_[k + 1] - row_start_[k];
    for (int c = super_[k]; c < super_[k + 1]; ++c) super_of_[c] = k;
    // The layout of the block is ours: the rows below the diagonal block sorted.
    std::sort(rows_.begin() + row_start_[k] + ncols, rows_.begin() + row_start_[k + 1]);
    x_start_[k + 1] = x_start_[k] + static_cast<long long>(nrows) * ncols;
    largest_update = std::max(largest_update, nrows - ncols);
  }
  lx_.assign(static_cast<size_t>(x_start_[nsuper]), 0.0);
  // Where each entry of M goes: lower entry (r, c) of P M P', r >= c, in c's supernode.
  std::vector<int> inverse(m);
  for (int k = 0; k < m; ++k) inverse[perm_[k]] = k;
  destination_.resize(row_index.size());
  for (int j = 0; j < m; ++j) {
    for (int t = column_start[j]; t < column_start[j + 1]; ++t) {
      const int pi = inverse[row_index[t]], pj = inverse[j];
      const int r = std::max(pi, pj), c = std::min(pi, pj);
      const int k = super_of_[c];
      const int ncols = super_[k + 1] - super_[k];
      const int nrows = row_start_[k + 1] - row_start_[k];
      const int* first = rows_.data() + row_start_[k];
      const int pos = r < super_[k + 1] ? r - super_[k]
                                        : static_cast<int>(std::lower_bound(first + ncols, first + nrows, r) - first);
      if (pos >= nrows || first[pos] != r) throw std::runtime_error("CHOLMOD: an entry of M is outside the factor");
      destination_[t] = x_start_[k] + static_cast<long long>(c - super_[k]) * nrows + pos;
    }
  }
  map_.assign(m, 0);
  update_ = MatrixXd::Zero(largest_update, largest_update);
  y_ = Eigen::VectorXd::Zero(m);
  t_ = Eigen::VectorXd::Zero(std::max(largest_update, 1));
}

// Right-looking supernodal Cholesky: for supernode k (columns C, rows below R),
// L_CC = chol(M_CC), L_RC = M_RC L_CC^-T, and the update L_RC L_RC' is subtracted from the
// columns R of the ancestors (each column of R lies in one ancestor, whose rows hold R's
// rows from that column on: the supernodal pattern is closed under elimination).
bool SupernodalCholesky::Factor(const std::vector<double>& values) {
  std::fill(lx_.begin(), lx_.end(), 0.0);
  for (size_t t = 0; t < values.size(); ++t) lx_[destination_[t]] += values[t];
  const int nsuper = static_cast<int>(super_.size()) - 1;
  for (int k = 0; k < nsuper; ++k) {
    const int ncols = super_[k + 1] - super_[k];
    const int nrows = row_start_[k + 1] - row_start_[k];
    const int below = nrows - ncols;
    Eigen::Map<MatrixXd> block(lx_.data() + x_start_[k], nrows, ncols);
    Eigen::Ref<MatrixXd> diagonal = block.topRows(ncols);
    Eigen::LLT<Eigen::Ref<MatrixXd>> llt(diagonal);  // in place, lower triangle
    if (llt.info() != Eigen::Success) return false;
    if (below == 0) continue;
    auto lower = block.bottomRows(below);
    diagonal.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(lower);
    auto update = update_.topLeftCorner(below, below);
    update.triangularView<Eigen::Lower>().setZero();
    update.selfadjointView<Eigen::Lower>().rankUpdate(lower);
    const int* r = rows_.data() + row_start_[k] + ncols;
    for (int a = 0; a < below;) {
      const int target = super_of_[r[a]];
      const int tcols = super_[target + 1] - super_[target];
      const int trows = row_start_[target + 1] - row_start_[target];
      const int* tr = rows_.data() + row_start_[target];
      for (int q = 0; q < trows; ++q) map_[tr[q]] = q;
      for (; a < below && r[a] < super_[target] + tcols; ++a) {
        double* column = lx_.data() + x_start_[target] + static_cast<long long>(r[a] - super_[target]) * trows;
        for (int b = a; b < below; ++b) column[map_[r[b]]] -= update(b, a);
      }
    }
  }
  return true;
}

// L z = P rhs forward (supernode by supernode), then L' w = z backward, rhs = P' w.
void SupernodalCholesky::Solve(double* rhs) {
  for (int k = 0; k < m_; ++k) y_[k] = rhs[perm_[k]];
  const int nsuper = static_cast<int>(super_.size()) - 1;
  for (int k = 0; k < nsuper; ++k) {
    const int ncols = super_[k + 1] - super_[k];
    const int nrows = row_start_[k + 1] - row_start_[k];
    const int below = nrows - ncols;
    Eigen::Map<const MatrixXd> block(lx_.data() + x_start_[k], nrows, ncols);
    auto yk = y_.segment(super_[k], ncols);
    block.topRows(ncols).triangularView<Eigen::Lower>().solveInPlace(yk);
    if (below == 0) continue;
    auto t = t_.head(below);
    t.noalias() = block.bottomRows(below) * yk;
    const int* r = rows_.data() + row_start_[k] + ncols;
    for (int b = 0; b < below; ++b) y_[r[b]] -= t[b];
  }
  for (int k = nsuper - 1; k >= 0; --k) {
    const int ncols = super_[k + 1] - super_[k];
    const int nrows = row_start_[k + 1] - row_start_[k];
    const int below = nrows - ncols;
    Eigen::Map<const MatrixXd> block(lx_.data() + x_start_[k], nrows, ncols);
    auto yk = y_.segment(super_[k], ncols);
    if (below > 0) {
      auto t = t_.head(below);
      const int* r = rows_.data() + row_start_[k] + ncols;
      for (int b = 0; b < below; ++b) t[b] = y_[r[b]];
      yk.noalias() -= block.bottomRows(below).transpose() * t;
    }
    block.topRows(ncols).transpose().triangularView<Eigen::Upper>().solveInPlace(yk);
  }
  for (int k = 0; k < m_; ++k) rhs[perm_[k]] = y_[k];
}

}  // namespace rampart::sdp::internal
