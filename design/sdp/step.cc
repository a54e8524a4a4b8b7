// Step stage of the interior-point solver (docs/sdp-solver.md, "Method" 2 and 4-8): the
// scaling, the predictor and corrector directions from the factored Schur complement
// with their dual refinement, the final affine step, the centring rule and the step
// lengths with their safeguards.
#include <algorithm>
#include <cmath>

#include "interior_point.h"

namespace rampart::sdp::internal {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void InteriorPoint::ComputeScaling() {
  for (int b = 0; b < nb_; ++b) {
    if (diagonal_[b]) {
      Xinv_.blocks[b] = X_.blocks[b].cwiseInverse();
      D_.blocks[b] = Y_.blocks[b].cwiseProduct(Xinv_.blocks[b]);
      continue;
    }
    MatrixXd& xinv = Xinv_.blocks[b];
    xinv.setIdentity();
    llt_x_[b].solveInPlace(xinv);
    // The Schur formation reads X^-1 by columns as rows: make it exactly symmetric.
    T1_.blocks[b] = xinv.transpose();
    xinv = 0.5 * (xinv + T1_.blocks[b]);
    if (options_.direction == SearchDirection::kNt) {
      // X = Lx Lx', K = Lx' Y Lx = V S^2 V'. G = Lx V S^-1/2 gives G^-1 X G^-T = S =
      // G' Y G; W = G G' satisfies W Y W = X and D = W^-1 = Ginv' Ginv, Ginv = S^1/2 V' Lx^-1.
      const auto Lx = llt_x_[b].matrixL();
      MatrixXd& k = T1_.blocks[b];
      k.noalias() = Y_.blocks[b] * Lx;
      T2_.blocks[b].noalias() = Lx.transpose() * k;
      eig_[b].compute(T2_.blocks[b], Eigen::ComputeEigenvectors);
      VectorXd& s = sigma_nt_[b];
      s = eig_[b].eigenvalues().cwiseMax(0.0).cwiseSqrt();
      MatrixXd& ginv = Ginv_.blocks[b];
      // Ginv' = Lx^-T V S^1/2.
      ginv = eig_[b].eigenvectors();
      Lx.transpose().solveInPlace(ginv);
      ginv = ginv * s.cwiseSqrt().asDiagonal();  // now Ginv'
      T2_.blocks[b].noalias() = ginv * ginv.transpose();
      D_.blocks[b] = 0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
    }
  }
}

// Both directions solve M dx = rhs with rhs_i = tr(F_i (R - S(P))) - r_i, where S(V) =
// sym(X^-1 V Y) (HKM) or sym(D V D) (NT), then dX = A(dx) + P and dY = R - S(dX).
// Every matrix that enters dY is made exactly symmetric (NT: D, S(V) and the corrector's
// R, whose products are symmetric only to rounding): A*(Y) and the ray tests read Y's
// upper triangle, its Cholesky factor the lower, while a certificate is the whole matrix.
// Near a ray dY = R - S(dX) cancels by orders of magnitude, and the NT products' rounding
// asymmetry accumulated in Y up to 7.5e-4 ||Y||_F (docs/sdp-solver.md, "NT certificates").
// Predictor (target mu = 0): R = -Y, so rhs = -c - A*(S(P)) (r = c).
void InteriorPoint::PredictorDirection() {
  for (int b = 0; b < nb_; ++b) {
    // S(P) once per iteration; the corrector reuses it.
    if (diagonal_[b]) {
      SP_.blocks[b] = P_.blocks[b].cwiseProduct(D_.blocks[b]);
    } else if (options_.direction == SearchDirection::kHkm) {
      T1_.blocks[b].noalias() = P_.blocks[b] * Y_.blocks[b];
      T2_.blocks[b].noalias() = Xinv_.blocks[b] * T1_.blocks[b];
      SP_.blocks[b] = 0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
    } else {
      T1_.blocks[b].noalias() = P_.blocks[b] * D_.blocks[b];
      T2_.blocks[b].noalias() = D_.blocks[b] * T1_.blocks[b];
      SP_.blocks[b] = 0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
    }
    R_.blocks[b] = -SP_.blocks[b];
  }
  ApplyAdjoint(R_, &rhs_);
  rhs_ -= problem_.c;
  for (int b = 0; b < nb_; ++b) R_.blocks[b] = -Y_.blocks[b];
  SolveForDirection();
}

// Corrector with target sigma mu and Mehrotra's second-order term dXa dYa (r = d):
// HKM: R = sigma mu X^-1 - Y - sym(X^-1 dXa dYa);
// NT:  R = Ginv' L_S^-1(sigma mu I - S^2 - sym(dX~ dY~)) Ginv with the scaled predictor
//      steps dX~ = Ginv dXa Ginv', dY~ = G' dYa G, L_S(H) = (S H + H S) / 2.
void InteriorPoint::CorrectorDirection(double sigma_mu) {
  for (int b = 0; b < nb_; ++b) {
    if (diagonal_[b]) {
      auto x = X_.blocks[b].array();
      R_.blocks[b] = (sigma_mu - dXa_.blocks[b].array() * dYa_.blocks[b].array()) / x -
                     Y_.blocks[b].array();
    } else if (options_.direction == SearchDirection::kHkm) {
      T1_.blocks[b].noalias() = dXa_.blocks[b] * dYa_.blocks[b];
      T2_.blocks[b].noalias() = Xinv_.blocks[b] * T1_.blocks[b];
      R_.blocks[b] = sigma_mu * Xinv_.blocks[b] - Y_.blocks[b] -
                     0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
    } else {
      const MatrixXd& gt = Ginv_.blocks[b];  // Ginv'
      const VectorXd& s = sigma_nt_[b];
      const int n = static_cast<int>(s.size());
      // dX~ = Ginv dXa Ginv' = gt' dXa gt; dY~ = G' dYa G with G = X gt S^-1
      // (G = Lx V S^-1/2 and gt = Lx^-T V S^1/2, so X gt = Lx V S^1/2 = G S).
      MatrixXd& t1 = T1_.blocks[b];
      MatrixXd& t2 = T2_.blocks[b];
      MatrixXd& r = R_.blocks[b];
      t1.noalias() = dXa_.blocks[b] * gt;
      r.noalias() = gt.transpose() * t1;  // dX~
      t1.noalias() = X_.blocks[b] * gt;   // G S
      t1 = t1 * s.cwiseInverse().asDiagonal();  // G
      t2.noalias() = dYa_.blocks[b] * t1;
      MatrixXd& dyt = Xinv_.blocks[b];  // X^-1 is not used by NT after the scaling
      dyt.noalias() = t1.transpose() * t2;  // dY~
      t2.noalias() = r * dyt;               // dX~ dY~
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          double h = -0.5 * (t2(i, j) + t2(j, i));
          if (i == j) h += sigma_mu - s[i] * s[i];
          r(i, j) = 2.0 * h / (s[i] + s[j]);
        }
      }
      t1.noalias() = r * gt.transpose();
      t2.noalias() = gt * t1;  // Ginv' R~ Ginv
      r = 0.5 * (t2 + t2.transpose());
    }
  }
  // rhs = A*(R - S(P)) - d (the -Y in R supplies -(c - d)); dY_ is the scratch here.
  for (int b = 0; b < nb_; ++b) dY_.blocks[b] = R_.blocks[b] - SP_.blocks[b];
  ApplyAdjoint(dY_, &rhs_);
  rhs_ -= d_;
  SolveForDirection();
}

void InteriorPoint::SolveForDirection() {
  schur_.Solve(&rhs_);
  dx_ = rhs_;
  ApplyA(dx_, &dX_);
  for (int b = 0; b < nb_; ++b) dX_.blocks[b] += P_.blocks[b];
  ApplyScaling(dX_, &cg_sv_);
  for (int b = 0; b < nb_; ++b) dY_.blocks[b] = R_.blocks[b] - cg_sv_.blocks[b];
  RefineDual();
}

void InteriorPoint::ApplyScaling(const BlockMatrix& V, BlockMatrix* out) {
  for (int b = 0; b < nb_; ++b) {
    if (diagonal_[b]) {
      out->blocks[b] = V.blocks[b].cwiseProduct(D_.blocks[b]);
    } else if (options_.direction == SearchDirection::kHkm) {
      T1_.blocks[b].noalias() = V.blocks[b] * Y_.blocks[b];
      T2_.blocks[b].noalias() = Xinv_.blocks[b] * T1_.blocks[b];
      out->blocks[b] = 0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
    } else {
      T1_.blocks[b].noalias() = V.blocks[b] * D_.blocks[b];
      T2_.blocks[b].noalias() = D_.blocks[b] * T1_.blocks[b];
      out->blocks[b] = 0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
    }
  }
}

// The direction must satisfy tr(F_i dY) = d_i. Rounding in M (whose condition grows
// like 1/mu^2) breaks this near the optimum; refine against the operator itself:
// e = d - A*(dY), M delta = -e, dx += delta, dX += A(delta), dY -= S(A(delta)).
void InteriorPoint::RefineDual() {
  const double target = 1e-2 * options_.dual_infeasibility_tolerance * (1.0 + norm_c_);
  double previous = kInfinity;
  for (int round = 0; round < 2; ++round) {
    ApplyAdjoint(dY_, &e_);
    e_ = d_ - e_;
    const double r = e_.norm();
    if (r <= target) return;
    if (!(r < 0.5 * previous)) break;
    previous = r;
    // dY = R - S(dX) with dX = A(dx) + P, so A*(dY) changes by -M delta when dx
    // changes by delta: delta = -M^-1 e.
    schur_.Solve(&e_);
    dx_ -= e_;
    ApplyA(e_, &AX_);
    ApplyScaling(AX_, &cg_sv_);
    for (int b = 0; b < nb_; ++b) {
      dX_.blocks[b] -= AX_.blocks[b];
      dY_.blocks[b] += cg_sv_.blocks[b];
    }
  }
  // The plain refinement stagnated (or used its rounds) above the target: the factor has
  // lost too much accuracy for it to converge. Conjugate gradients, preconditioned by the
  // same factor, still converge on its few badly approximated directions. Only in the end
  // game (the best iterate within 1e4 times the tolerances, where the dual residual must
  // reach the tolerance; on every iteration in the retry from a larger start) and when the
  // error is not small against the residual d the step is meant to remove: a step alpha
  // leaves (1 - alpha) d + alpha e.
  if (!exact_steps_ && !refine_throughout_) return;
  ApplyAdjoint(dY_, &e_);
  e_ = d_ - e_;
  const double error = e_.norm();
  if (error > target && error > kCgErrorFraction * d_.norm()) ConjugateGradientRefinement(target);
}

// Solves A*(S(A(delta))) = -e for the correction of dx by conjugate gradients on the
// operator itself (not the formed M), preconditioned by the Schur factor; the operator is
// symmetric positive definite (S is for HKM on the symmetric matrices in the trace inner
// product, and for NT). Kept only if the recomputed residual ||d - A*(dY)|| fell.
double InteriorPoint::ConjugateGradientRefinement(double target) {
  const double start = e_.norm();
  cg_dx_ = dx_;
  for (int b = 0; b < nb_; ++b) {
    cg_dX_.blocks[b] = dX_.blocks[b];
    cg_dY_.blocks[b] = dY_.blocks[b];
  }
  // Residual of K dx = b in the unknown dx: r = b - K dx = A*(dY) - d = -e.
  cg_r_ = -e_;
  cg_z_ = cg_r_;
  schur_.ApplyFactorInverse(&cg_z_);
  cg_p_ = cg_z_;
  double rz = cg_r_.dot(cg_z_);
  double best = start;
  int best_k = 0;
  for (int k = 0; k < kCgIterations && rz > 0.0; ++k) {
    ApplyA(cg_p_, &AX_);
    ApplyScaling(AX_, &cg_sv_);
    ApplyAdjoint(cg_sv_, &cg_q_);  // K p
    const double pq = cg_p_.dot(cg_q_);
    if (!(pq > 0.0)) break;
    const double alpha = rz / pq;
    dx_ += alpha * cg_p_;
    for (int b = 0; b < nb_; ++b) {
      dX_.blocks[b] += alpha * AX_.blocks[b];
      dY_.blocks[b] -= alpha * cg_sv_.blocks[b];
    }
    cg_r_ -= alpha * cg_q_;
    const double r = cg_r_.norm();
    if (r < best) {
      best = r;
      best_k = k;
    }
    // Converged, or stagnating (the preconditioner is too poor, or rounding in evaluating
    // A*(dY) is the floor): stop.
    if (r <= target || k - best_k >= kCgStagnation) break;
    cg_z_ = cg_r_;
    schur_.ApplyFactorInverse(&cg_z_);
    const double rz_next = cg_r_.dot(cg_z_);
    cg_p_ = cg_z_ + (rz_next / rz) * cg_p_;
    rz = rz_next;
  }
  ApplyAdjoint(dY_, &e_);
  e_ = d_ - e_;
  const double end = e_.norm();
  if (end < start) return end;
  dx_ = cg_dx_;
  for (int b = 0; b < nb_; ++b) {
    dX_.blocks[b] = cg_dX_.blocks[b];
    dY_.blocks[b] = cg_dY_.blocks[b];
  }
  return start;
}

// Near the end the predictor point itself may meet the tolerances: take it (the next
// iteration's residual test decides). Avoids corrector steps on an M whose condition has
// grown like 1/mu^2 (CSDP does the same).
bool InteriorPoint::TryFinalAffineStep(double max_primal, double max_dual, Step* step) {
  const double tau = options_.step_fraction_to_boundary;
  const Measures& r = measures_;
  const double apc = std::min(1.0, tau * max_primal);
  const double adc = std::min(1.0, tau * max_dual);
  ApplyAdjoint(dYa_, &e_);
  const double pobj_c = r.primal_objective + apc * problem_.c.dot(dxa_);
  const double dobj_c = r.dual_objective + adc * Inner(F0_, dYa_);
  const double gap_c = std::fabs(pobj_c - dobj_c) / (1.0 + std::fabs(pobj_c) + std::fabs(dobj_c));
  const double p_c = (1.0 - apc) * r.primal_infeasibility;
  const double d_c = (d_ - adc * e_).norm() / (1.0 + norm_c_);
  if (gap_c <= options_.relative_gap_tolerance && p_c <= options_.primal_infeasibility_tolerance &&
      d_c <= options_.dual_infeasibility_tolerance && TryFactor(X_, apc, dXa_, &llt_x_) &&
      TryFactor(Y_, adc, dYa_, &llt_y_)) {
    x_ += apc * dxa_;
    for (int b = 0; b < nb_; ++b) {
      X_.blocks[b] += apc * dXa_.blocks[b];
      Y_.blocks[b] += adc * dYa_.blocks[b];
    }
    *step = Step{apc, adc, 0.0};
    return true;
  }
  // Restore the factors of the current point if a test factorisation replaced them.
  TryFactor(X_, 0.0, dXa_, &llt_x_);
  TryFactor(Y_, 0.0, dYa_, &llt_y_);
  return false;
}

// docs/sdp-solver.md, "Method" 6. kMehrotra: sigma = (mu_aff / mu)^3. kAdaptive (CSDP's
// rule): aim at the predictor's mu_plus (at most 0.9 mu) until both residuals are within a
// tenth of the tolerances, then mu gamma^(alpha_p + alpha_d) after good steps; once
// feasible, at most mu / 2. More centring than sigma^3 keeps M better conditioned.
double InteriorPoint::Centring(double max_primal, double max_dual, const Step& previous) const {
  const double n = static_cast<double>(total_dimension_);
  const double mu = measures_.mu;
  const double ap = std::min(1.0, max_primal);
  const double ad = std::min(1.0, max_dual);
  const double mu_aff = (Inner(X_, Y_) + ap * Inner(dXa_, Y_) + ad * Inner(X_, dYa_) +
                         ap * ad * Inner(dXa_, dYa_)) / n;
  const double sigma = std::clamp(std::pow(std::max(mu_aff, 0.0) / mu, 3.0), 0.0, 1.0);
  if (options_.centering != CenteringRule::kAdaptive) return sigma;
  const double tau = options_.step_fraction_to_boundary;
  const double apt = std::min(1.0, tau * max_primal), adt = std::min(1.0, tau * max_dual);
  double muplus = (Inner(X_, Y_) + apt * Inner(dXa_, Y_) + adt * Inner(X_, dYa_) +
                   apt * adt * Inner(dXa_, dYa_)) / n;
  if (muplus < 0.0) muplus = mu / 2;
  const double gamma = muplus / mu;
  const double rel_p = measures_.primal_infeasibility, rel_d = measures_.dual_infeasibility;
  const bool feasible = rel_p < 0.1 * options_.primal_infeasibility_tolerance &&
                        rel_d < 0.1 * options_.dual_infeasibility_tolerance;
  const double a_p = previous.primal, a_d = previous.dual;
  double target;
  if (feasible && a_p > 0.2 && a_d > 0.2 && gamma < 1.0 && a_p + a_d > 1.0) {
    target = mu * std::pow(gamma, a_p + a_d);
  } else {
    target = std::min(muplus, 0.9 * mu);
  }
  if (rel_p < 0.9 * options_.primal_infeasibility_tolerance &&
      rel_d < 0.9 * options_.dual_infeasibility_tolerance && target > mu / 2) {
    target = mu / 2;
  }
  return target / mu;
}

// The safeguard cut the dual step: the direction's error A*(dY) - d would raise the dual
// residual. Its projection onto {A*(dY) = d} with the Gram matrix (the restoration of
// UpdateResiduals, applied to the direction) leaves the residual (1 - alpha) d instead;
// taken when it allows a longer step than the cut (e_ holds A*(dY) on entry and exit).
void InteriorPoint::ProjectedDualStep(double* alpha_d) {
  if (!have_gram_) return;
  Eigen::VectorXd z = d_ - e_;
  SolveGram(&z);
  ApplyA(z, &dY_restore_);
  for (int b = 0; b < nb_; ++b) dY_restore_.blocks[b] += dY_.blocks[b];
  const double alpha = std::min(1.0, options_.step_fraction_to_boundary * MaxStep(Y_, llt_y_, dY_restore_));
  if (!(alpha > *alpha_d)) return;
  for (int b = 0; b < nb_; ++b) dY_.blocks[b] = dY_restore_.blocks[b];
  ApplyAdjoint(dY_, &e_);
  *alpha_d = alpha;
}

bool InteriorPoint::StepLengths(int iteration, Step* step) {
  const double tau = options_.step_fraction_to_boundary;
  double alpha_p = std::min(1.0, tau * MaxStep(X_, llt_x_, dX_));
  double alpha_d = std::min(1.0, tau * MaxStep(Y_, llt_y_, dY_));
  // Do not let the dual residual grow far above the best seen (CSDP's safeguard):
  // rounding in the direction can otherwise undo dual feasibility near the end.
  ApplyAdjoint(dY_, &e_);
  const double rel_d = measures_.dual_infeasibility;
  double limit = 100.0 * progress_.best_dual_infeasibility;
  if (iteration < 10 || rel_d > 0.01) limit = 1000.0 * rel_d;
  limit = std::max(limit, options_.dual_infeasibility_tolerance);
  // After kFloorStall iterations in a row in which no cut met the limit (the dual step held
  // at its floor 0.8^15 while the residual did not fall), holding on only stalls: a step may
  // then keep the current residual, and the direction projected onto A*(dY) = d is tried.
  // The stall ends only when the residual is back under the ordinary limit.
  const bool stalled = dual_floor_cuts_ >= kFloorStall;
  const bool over = rel_d > limit;
  if (stalled) limit = std::max(limit, rel_d);
  int cuts = 0;
  for (; cuts < 15 && (d_ - alpha_d * e_).norm() / (1.0 + norm_c_) > limit; ++cuts) {
    alpha_d *= 0.8;
  }
  const bool floor = cuts == 15 && (d_ - alpha_d * e_).norm() / (1.0 + norm_c_) > limit;
  if (floor) {
    ++dual_floor_cuts_;
  } else if (!(stalled && over)) {
    dual_floor_cuts_ = 0;
  }
  if (stalled && cuts > 0) ProjectedDualStep(&alpha_d);
  // Safeguard against rounding at the boundary: shrink until the Cholesky succeeds.
  int shrink = 0;
  while (!TryFactor(X_, alpha_p, dX_, &llt_x_) && shrink < 30) {
    alpha_p *= 0.8;
    ++shrink;
  }
  while (!TryFactor(Y_, alpha_d, dY_, &llt_y_) && shrink < 60) {
    alpha_d *= 0.8;
    ++shrink;
  }
  step->primal = alpha_p;
  step->dual = alpha_d;
  if (shrink >= 30) {
    // Restore the factors of the current point.
    TryFactor(X_, 0.0, dX_, &llt_x_);
    TryFactor(Y_, 0.0, dY_, &llt_y_);
    return false;
  }
  return true;
}

// Cheap test first: V + dV / tau positive definite means the full step is allowed. Else
// alpha = -1 / lambda_min(L^-1 dV L^-T), by Lanczos on large blocks away from the end game.
double InteriorPoint::MaxStep(const BlockMatrix& V, const std::vector<Eigen::LLT<MatrixXd>>& llt,
                              const BlockMatrix& dV) {
  const double full = 1.0 / options_.step_fraction_to_boundary;
  bool full_ok = true;
  for (int b = 0; b < nb_ && full_ok; ++b) {
    if (diagonal_[b]) {
      full_ok = ((V.blocks[b] + full * dV.blocks[b]).array() > 0.0).all();
    } else {
      T1_.blocks[b] = V.blocks[b] + full * dV.blocks[b];
      check_llt_[b].compute(T1_.blocks[b]);
      full_ok = check_llt_[b].info() == Eigen::Success;
    }
  }
  if (full_ok) return full;
  double alpha = kInfinity;
  for (int b = 0; b < nb_; ++b) {
    if (diagonal_[b]) {
      const auto& v = V.blocks[b];
      const auto& dv = dV.blocks[b];
      for (int k = 0; k < v.rows(); ++k) {
        if (dv(k, 0) < 0.0) alpha = std::min(alpha, -v(k, 0) / dv(k, 0));
      }
    } else if (!exact_steps_ && V.blocks[b].rows() > kLanczosMinOrder) {
      const double lmin = LanczosLambdaMin(b, llt[b], dV.blocks[b]);
      if (lmin < 0.0) alpha = std::min(alpha, -1.0 / lmin);
    } else {
      MatrixXd& t = T1_.blocks[b];
      MatrixXd& u = T2_.blocks[b];
      t = dV.blocks[b];
      llt[b].matrixL().solveInPlace(t);
      u = t.transpose();
      llt[b].matrixL().solveInPlace(u);
      eig_[b].compute(u, Eigen::EigenvaluesOnly);
      const double lmin = eig_[b].eigenvalues()(0);
      if (lmin < 0.0) alpha = std::min(alpha, -1.0 / lmin);
    }
  }
  return alpha;
}

// Lower estimate of lambda_min(L^-1 dV L^-T) by Lanczos with full reorthogonalisation (at
// most kLanczosSteps matrix-vector products of 3 n^2 flops each instead of an O(n^3)
// eigenvalue decomposition): the smallest Ritz value minus its residual bound
// beta_k |s_k|, so the estimate errs towards shorter steps.
double InteriorPoint::LanczosLambdaMin(int b, const Eigen::LLT<MatrixXd>& llt,
                                       const MatrixXd& dV) {
  const int n = static_cast<int>(dV.rows());
  const int kmax = std::min(n, kLanczosSteps);
  MatrixXd& Q = lanczos_basis_[b];
  VectorXd& w = lanczos_w_[b];
  VectorXd& diag = lanczos_diag_[b];
  VectorXd& sub = lanczos_sub_[b];
  // Deterministic start vector with components of both signs.
  for (int i = 0; i < n; ++i) Q(i, 0) = 1.0 + 0.5 * std::sin(1.0 + 3.7 * i);
  Q.col(0).normalize();
  int k = 0;
  double beta = 0.0;
  for (; k < kmax; ++k) {
    // w = L^-1 dV L^-T q_k
    w = Q.col(k);
    llt.matrixL().transpose().solveInPlace(w);
    lanczos_t_[b].noalias() = dV.selfadjointView<Eigen::Lower>() * w;
    llt.matrixL().solveInPlace(lanczos_t_[b]);
    w = lanczos_t_[b];
    diag[k] = Q.col(k).dot(w);
    // Full reorthogonalisation (twice is enough).
    for (int pass = 0; pass < 2; ++pass) {
      lanczos_c_[b].head(k + 1).noalias() = Q.leftCols(k + 1).transpose() * w;
      w.noalias() -= Q.leftCols(k + 1) * lanczos_c_[b].head(k + 1);
    }
    beta = w.norm();
    if (k + 1 == kmax || beta <= 1e-12 * std::fabs(diag[k])) {
      ++k;
      break;
    }
    sub[k] = beta;
    Q.col(k + 1) = w / beta;
  }
  lanczos_eig_[b].computeFromTridiagonal(diag.head(k), sub.head(std::max(k - 1, 0)),
                                         Eigen::ComputeEigenvectors);
  const double theta = lanczos_eig_[b].eigenvalues()(0);
  const double bound = (k == n) ? 0.0 : beta * std::fabs(lanczos_eig_[b].eigenvectors()(k - 1, 0));
  return theta - bound;
}

bool InteriorPoint::TryFactor(const BlockMatrix& V, double alpha, const BlockMatrix& dV,
                              std::vector<Eigen::LLT<MatrixXd>>* llt) {
  for (int b = 0; b < nb_; ++b) {
    if (diagonal_[b]) {
      if (((V.blocks[b] + alpha * dV.blocks[b]).array() <= 0.0).any()) return false;
    } else {
      T1_.blocks[b] = V.blocks[b] + alpha * dV.blocks[b];
      (*llt)[b].compute(T1_.blocks[b]);
      if ((*llt)[b].info() != Eigen::Success) return false;
    }
  }
  return true;
}

}  // namespace rampart::sdp::internal
