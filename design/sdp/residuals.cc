// Residual stage of the interior-point solver (docs/sdp-solver.md, "Method" 1 and 9,
// "DIMACS errors"): the operators A(x) = sum F_i x_i and A*(Y) = (tr(F_i Y))_i, the primal
// residual P = A(x) - F_0 - X, the dual residual d = c - A*(Y) with the dual restoration,
// the relative measures of the status tests and the DIMACS errors.
#include <algorithm>
#include <cmath>

#include "interior_point.h"

namespace rampart::sdp::internal {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void InteriorPoint::AddMatrix(int k, double alpha, BlockMatrix* out) const {
  for (const Entry& e : problem_.constraint_matrices[k]) {
    MatrixXd& blk = out->blocks[e.block];
    if (diagonal_[e.block]) {
      blk(e.row, 0) += alpha * e.value;
    } else {
      blk(e.row, e.col) += alpha * e.value;
      if (e.row != e.col) blk(e.col, e.row) += alpha * e.value;
    }
  }
}

void InteriorPoint::ApplyA(const VectorXd& v, BlockMatrix* out) const {
  for (MatrixXd& blk : out->blocks) blk.setZero();
  for (int i = 0; i < m_; ++i) {
    if (v[i] != 0.0) AddMatrix(i + 1, v[i], out);
  }
}

void InteriorPoint::ApplyAdjoint(const BlockMatrix& B, VectorXd* out) const {
  for (int i = 0; i < m_; ++i) {
    double s = 0.0;
    for (const Entry& e : problem_.constraint_matrices[i + 1]) {
      const MatrixXd& blk = B.blocks[e.block];
      if (diagonal_[e.block]) {
        s += e.value * blk(e.row, 0);
      } else {
        s += (e.row == e.col ? 1.0 : 2.0) * e.value * blk(e.row, e.col);
      }
    }
    (*out)[i] = s;
  }
}

void InteriorPoint::UpdateResiduals(bool restore_dual) {
  ApplyA(x_, &AX_);
  for (int b = 0; b < nb_; ++b) P_.blocks[b] = AX_.blocks[b] - F0_.blocks[b] - X_.blocks[b];
  ApplyAdjoint(Y_, &aty_);
  d_ = problem_.c - aty_;
  if (restore_dual) RestoreDualFeasibility();
  Measures& r = measures_;
  r.primal_objective = problem_.c.dot(x_);
  r.dual_objective = Inner(F0_, Y_);
  r.mu = Inner(X_, Y_) / static_cast<double>(total_dimension_);
  r.relative_gap = std::fabs(r.primal_objective - r.dual_objective) /
                   (1.0 + std::fabs(r.primal_objective) + std::fabs(r.dual_objective));
  r.primal_infeasibility = Norm(P_) / (1.0 + norm_f0_);
  r.dual_infeasibility = d_.norm() / (1.0 + norm_c_);
}

// Near the optimum rounding in the HKM/NT formulas lets tr(F_i Y) drift from c_i.
// Y + sum_i F_i z_i with G z = d restores it exactly (G_ij = tr(F_i F_j)); kept only if Y
// stays positive definite.
void InteriorPoint::RestoreDualFeasibility() {
  if (!(have_gram_ && d_.norm() <= 1e-4 * (1.0 + norm_c_) && d_.norm() > 0.0)) return;
  e_ = d_;
  SolveGram(&e_);
  ApplyA(e_, &dY_restore_);
  if (TryFactor(Y_, 1.0, dY_restore_, &llt_y_)) {
    for (int b = 0; b < nb_; ++b) Y_.blocks[b] += dY_restore_.blocks[b];
    ApplyAdjoint(Y_, &aty_);
    d_ = problem_.c - aty_;
  } else {
    TryFactor(Y_, 0.0, dY_restore_, &llt_y_);
  }
}

double InteriorPoint::LambdaMin(const BlockMatrix& V) {
  double lmin = kInfinity;
  for (int b = 0; b < nb_; ++b) {
    if (diagonal_[b]) {
      lmin = std::min(lmin, V.blocks[b].minCoeff());
    } else {
      T1_.blocks[b] = V.blocks[b];
      eig_[b].compute(T1_.blocks[b], Eigen::EigenvaluesOnly);
      lmin = std::min(lmin, eig_[b].eigenvalues()(0));
    }
  }
  return lmin;
}

// Mittelmann's six measures in the SDPA form (docs/sdp-solver.md, "DIMACS errors").
void InteriorPoint::DimacsErrors(double out[6]) {
  const double pobj = measures_.primal_objective, dobj = measures_.dual_objective;
  const double den = 1.0 + std::fabs(pobj) + std::fabs(dobj);
  out[0] = d_.norm() / (1.0 + max_abs_c_);
  out[1] = std::max(0.0, -LambdaMin(Y_)) / (1.0 + max_abs_c_);
  out[2] = Norm(P_) / (1.0 + max_abs_f0_);
  out[3] = std::max(0.0, -LambdaMin(X_)) / (1.0 + max_abs_f0_);
  out[4] = (pobj - dobj) / den;
  out[5] = Inner(X_, Y_) / den;
}

}  // namespace rampart::sdp::internal
