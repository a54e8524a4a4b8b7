// Primal-dual interior-point method for the SDPA standard form (docs/sdp-solver.md).
//
//   primal  min c'x   s.t.  X = sum_i F_i x_i - F_0 >= 0
//   dual    max tr(F_0 Y)  s.t.  tr(F_i Y) = c_i,  Y >= 0
//
// Infeasible-start path following with Mehrotra's predictor-corrector, HKM (default)
// or NT direction, Schur complement in schur.cc, CSDP-style ratio tests and a projected
// dual ray for infeasibility certificates (phase 1 as a fallback).
#include "rampart/sdp/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "chordal.h"
#include "reporting.h"
#include "schur.h"

namespace rampart::sdp {

using Eigen::MatrixXd;
using Eigen::VectorXd;

bool SolverOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error != nullptr) *error = m;
    return false;
  };
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(relative_gap_tolerance)) return fail("relative_gap_tolerance must be > 0");
  if (!positive(primal_infeasibility_tolerance)) {
    return fail("primal_infeasibility_tolerance must be > 0");
  }
  if (!positive(dual_infeasibility_tolerance)) {
    return fail("dual_infeasibility_tolerance must be > 0");
  }
  if (!positive(reduced_relative_gap_tolerance) ||
      reduced_relative_gap_tolerance < relative_gap_tolerance) {
    return fail("reduced_relative_gap_tolerance must be >= relative_gap_tolerance > 0");
  }
  if (!positive(reduced_infeasibility_tolerance) ||
      reduced_infeasibility_tolerance <
          std::max(primal_infeasibility_tolerance, dual_infeasibility_tolerance)) {
    return fail("reduced_infeasibility_tolerance must be >= the infeasibility tolerances");
  }
  if (!positive(infeasibility_certificate_tolerance)) {
    return fail("infeasibility_certificate_tolerance must be > 0");
  }
  if (chordal_min_order < 2) return fail("chordal_min_order must be >= 2");
  if (!(chordal_max_storage_fraction > 0.0 && chordal_max_storage_fraction <= 1.0)) {
    return fail("chordal_max_storage_fraction must be in (0, 1]");
  }
  if (!positive(certificate_margin_tolerance)) {
    return fail("certificate_margin_tolerance must be > 0");
  }
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(step_fraction_to_boundary > 0.0 && step_fraction_to_boundary < 1.0)) {
    return fail("step_fraction_to_boundary must be in (0, 1)");
  }
  if (!(max_time_seconds > 0.0)) return fail("max_time_seconds must be > 0");
  if (verbosity < 0) return fail("verbosity must be >= 0");
  return true;
}

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double Inner(const BlockMatrix& a, const BlockMatrix& b) {
  double s = 0.0;
  for (size_t k = 0; k < a.blocks.size(); ++k) s += a.blocks[k].cwiseProduct(b.blocks[k]).sum();
  return s;
}
/// tr of a block matrix; diagonal blocks are stored as columns (n x 1).
double Trace(const BlockMatrix& a) {
  double s = 0.0;
  for (const MatrixXd& blk : a.blocks) s += blk.cols() == 1 ? blk.sum() : blk.trace();
  return s;
}
/// Whether a certificate's proven margin is a verdict: margin > tol (1 + scale), with
/// scale ||F_0||_F for a dual ray, ||c||_2 for a primal ray (docs/sdp-solver.md,
/// "Certificate margin").
bool MeaningfulMargin(double margin, double scale, double tol) {
  return std::isfinite(margin) && margin > tol * (1.0 + scale);
}
std::string RoundingLevelMessage(const char* what, double margin, double scale) {
  return fmt::format("infeasible only at rounding level: margin {:.3e} ({}; relative {:.3e})",
                     margin, what, margin / (1.0 + scale));
}
double Norm(const BlockMatrix& a) {
  double s = 0.0;
  for (const MatrixXd& blk : a.blocks) s += blk.squaredNorm();
  return std::sqrt(s);
}

/// The interior-point iteration. Every workspace is allocated in the constructor.
class InteriorPoint {
 public:
  /// ray_constraints: the dual-ray test uses the leading ray_constraints constraints
  /// only (-1: all). The phase-1 problem passes the original m, so a phase-1 iterate can
  /// certify the original problem's primal infeasibility.
  InteriorPoint(const Problem& problem, const SolverOptions& options, int ray_constraints = -1)
      : problem_(problem),
        options_(options),
        m_(problem.num_variables()),
        nb_(static_cast<int>(problem.blocks.size())),
        schur_(problem, options.schur_factorization),
        k_(ray_constraints < 0 ? problem.num_variables() : ray_constraints) {
    for (const BlockStructure& s : problem.blocks) {
      diagonal_.push_back(s.type == BlockType::kDiagonal);
      total_dimension_ += s.size;
    }
    auto alloc = [&](BlockMatrix* b) {
      b->blocks.clear();
      for (const BlockStructure& s : problem.blocks) {
        b->blocks.push_back(
            MatrixXd::Zero(s.size, s.type == BlockType::kDiagonal ? 1 : s.size));
      }
    };
    for (BlockMatrix* b : {&F0_, &X_, &Y_, &Xinv_, &P_, &dX_, &dY_, &dXa_, &dYa_, &R_, &T1_,
                           &T2_, &AX_, &D_, &Ginv_, &SP_}) {
      alloc(b);
    }
    // Reserved first: a reallocation would copy the preallocated LLT / eigensolvers, whose
    // size constructors leave `m_info` uninitialised (a read UBSan reports).
    for (auto* v : {&llt_x_, &llt_y_, &check_llt_}) v->reserve(nb_);
    eig_.reserve(nb_);
    lanczos_eig_.reserve(nb_);
    for (const BlockStructure& s : problem.blocks) {
      const int n = s.type == BlockType::kDiagonal ? 1 : s.size;
      llt_x_.emplace_back(n);
      llt_y_.emplace_back(n);
      check_llt_.emplace_back(n);
      eig_.emplace_back(n);
      sigma_nt_.push_back(VectorXd::Zero(n));
      const int k = std::min(n, kLanczosSteps);
      lanczos_basis_.push_back(MatrixXd::Zero(n, k + 1));
      lanczos_w_.push_back(VectorXd::Zero(n));
      lanczos_t_.push_back(VectorXd::Zero(n));
      lanczos_c_.push_back(VectorXd::Zero(k + 1));
      lanczos_diag_.push_back(VectorXd::Zero(k + 1));
      lanczos_sub_.push_back(VectorXd::Zero(k + 1));
      lanczos_eig_.emplace_back(k + 1);
    }
    x_ = VectorXd::Zero(m_);
    dx_ = VectorXd::Zero(m_);
    rhs_ = VectorXd::Zero(m_);
    aty_ = VectorXd::Zero(m_);
    d_ = VectorXd::Zero(m_);
    e_ = VectorXd::Zero(m_);
    AddMatrix(0, 1.0, &F0_);
    norm_f0_ = Norm(F0_);
    norm_c_ = problem.c.norm();
    max_abs_f0_ = 0.0;
    for (const MatrixXd& blk : F0_.blocks) max_abs_f0_ = std::max(max_abs_f0_, blk.cwiseAbs().maxCoeff());
    max_abs_c_ = m_ > 0 ? problem.c.cwiseAbs().maxCoeff() : 0.0;
    alloc(&dY_restore_);
    alloc(&ray_);
    alloc(&best_X_);
    alloc(&best_Y_);
    dxa_ = VectorXd::Zero(m_);
    best_x_ = VectorXd::Zero(m_);
    if (m_ > 0 && m_ <= 3000) {
      MatrixXd gram(m_, m_);
      for (int i = 0; i < m_; ++i) {
        for (MatrixXd& blk : T1_.blocks) blk.setZero();
        AddMatrix(i + 1, 1.0, &T1_);
        ApplyAdjoint(T1_, &e_);
        gram.col(i) = e_;
      }
      gram_.compute(gram);
      have_gram_ = gram_.info() == Eigen::Success;
      if (k_ > 0) {
        ray_gram_.compute(gram.topLeftCorner(k_, k_));
        have_ray_gram_ = ray_gram_.info() == Eigen::Success;
      }
      ray_z_ = VectorXd::Zero(k_);
    }
  }

  SolverSummary Run(Solution* solution);

  /// Cleanup of an approximate dual ray y (y >= 0, tr(F_0 y) > 0, tr(F_i y) ~ 0 for the
  /// leading k_ constraints), e.g. a phase-1 optimum Y* / t* whose residual exceeds the
  /// certificate tolerance because t* is small. Near-degenerate certificates are often of
  /// low rank (the only rays are singular), so neither a projection onto
  /// {tr(F_i Y) = 0} (which leaves the cone) nor alternating projections (sublinear at a
  /// singular intersection) reach the tolerance. Instead: y = W W' restricted to the
  /// eigenpairs above kCleanupRank * lambda_max(y) (per block; diagonal blocks y = w o w),
  /// and Gauss-Newton on W for the k_ + 1 equations
  ///   tr(W' F_i W) = 0 (i = 1..k_),  tr(W' F_0 W) = 1,
  /// least-squares steps J dW = -g with J's rows 2 vec(F_i W) (a complete orthogonal
  /// decomposition, so rank-deficient J is fine). After each step the candidate
  /// Y = W W' + s I, s the smallest of 0, 1e-16 ||Y||_F 4^j (j < 12) with a Cholesky
  /// factor per block, normalised to tr(F_0 Y) = 1, is accepted when
  /// ||(tr(F_i Y))_i||_2 <= the certificate tolerance. True with *ray and *residual
  /// then. Skipped (false) when the Jacobian would exceed kCleanupMaxEntries entries.
  /// ||F_0||_F of this problem (the phase-1 problem keeps the original F_0).
  double norm_f0() const { return norm_f0_; }
  /// ||(tr(F_i Y))_i||_2 / scale over the leading ray_constraints constraints (for the
  /// phase-1 problem: the original problem's constraints).
  double RayResidual(const BlockMatrix& y, double scale) {
    ApplyAdjoint(y, &e_);
    return e_.head(k_).norm() / scale;
  }
  bool CleanDualRay(const BlockMatrix& y, BlockMatrix* ray, double* residual) {
    // Factor of y / tr(F_0 y) above the rank threshold.
    const double t0 = Inner(F0_, y);
    if (!(t0 > 0.0)) return false;
    double lmax = 0.0;
    std::vector<VectorXd> lambda(nb_);
    std::vector<MatrixXd> vectors(nb_);
    for (int b = 0; b < nb_; ++b) {
      if (diagonal_[b]) {
        lambda[b] = y.blocks[b].col(0) / t0;
      } else {
        eig_[b].compute(y.blocks[b], Eigen::ComputeEigenvectors);
        lambda[b] = eig_[b].eigenvalues() / t0;
        vectors[b] = eig_[b].eigenvectors();
      }
      if (lambda[b].size() > 0) lmax = std::max(lmax, lambda[b].maxCoeff());
    }
    if (!(lmax > 0.0)) return false;
    std::vector<MatrixXd> w(nb_);
    std::vector<std::vector<int>> kept(nb_);  // diagonal blocks: kept entries
    long unknowns = 0;
    for (int b = 0; b < nb_; ++b) {
      const int n = static_cast<int>(lambda[b].size());
      if (diagonal_[b]) {
        for (int k = 0; k < n; ++k) {
          if (lambda[b][k] > kCleanupRank * lmax) kept[b].push_back(k);
        }
        w[b] = VectorXd::Zero(n);
        for (int k : kept[b]) w[b](k, 0) = std::sqrt(lambda[b][k]);
        unknowns += static_cast<long>(kept[b].size());
      } else {
        int r = 0;
        while (r < n && lambda[b][n - 1 - r] > kCleanupRank * lmax) ++r;
        w[b] = vectors[b].rightCols(r) * lambda[b].tail(r).cwiseSqrt().asDiagonal();
        unknowns += static_cast<long>(n) * r;
      }
    }
    const long rows = k_ + 1;
    if (unknowns == 0 || rows * unknowns > kCleanupMaxEntries) return false;
    MatrixXd jac(rows, unknowns);
    VectorXd g(rows);
    std::vector<MatrixXd> fw(nb_);
    for (int step = 0; step < kCleanupSteps; ++step) {
      // g_i = tr(W' F_i W) and J's row i = 2 vec(F_i W), F_i from its entries.
      for (long i = 0; i < rows; ++i) {
        const int k = static_cast<int>(i);  // F_0, then F_1..F_k_
        for (int b = 0; b < nb_; ++b) fw[b] = MatrixXd::Zero(w[b].rows(), w[b].cols());
        for (const Entry& e : problem_.constraint_matrices[k]) {
          MatrixXd& f = fw[e.block];
          const MatrixXd& wb = w[e.block];
          if (diagonal_[e.block]) {
            f(e.row, 0) += e.value * wb(e.row, 0);
          } else {
            f.row(e.row) += e.value * wb.row(e.col);
            if (e.row != e.col) f.row(e.col) += e.value * wb.row(e.row);
          }
        }
        double gi = 0.0;
        long col = 0;
        for (int b = 0; b < nb_; ++b) {
          gi += w[b].cwiseProduct(fw[b]).sum();
          if (diagonal_[b]) {
            for (int kk : kept[b]) jac(i, col++) = 2.0 * fw[b](kk, 0);
          } else {
            for (int c = 0; c < w[b].cols(); ++c) {
              for (int r = 0; r < w[b].rows(); ++r) jac(i, col++) = 2.0 * fw[b](r, c);
            }
          }
        }
        g[i] = i == 0 ? gi - 1.0 : gi;
      }
      const VectorXd d = jac.completeOrthogonalDecomposition().solve(-g);
      if (!d.allFinite()) return false;
      long col = 0;
      for (int b = 0; b < nb_; ++b) {
        if (diagonal_[b]) {
          for (int kk : kept[b]) w[b](kk, 0) += d[col++];
        } else {
          for (int c = 0; c < w[b].cols(); ++c) {
            for (int r = 0; r < w[b].rows(); ++r) w[b](r, c) += d[col++];
          }
        }
      }
      // Candidate W W' + s I.
      for (int b = 0; b < nb_; ++b) {
        if (diagonal_[b]) {
          ray_.blocks[b] = w[b].cwiseProduct(w[b]);
        } else {
          ray_.blocks[b].noalias() = w[b] * w[b].transpose();
        }
      }
      const double norm = Norm(ray_);
      double shift = 0.0;
      for (int j = 0; j < 12; ++j) {
        for (int b = 0; b < nb_; ++b) {
          T2_.blocks[b] = ray_.blocks[b];
          if (diagonal_[b]) {
            T2_.blocks[b].array() += shift;
          } else {
            T2_.blocks[b].diagonal().array() += shift;
          }
        }
        const double t = Inner(F0_, T2_);
        if (!(t > 0.0)) return false;
        bool pd = true;
        for (int b = 0; b < nb_ && pd; ++b) {
          T2_.blocks[b] /= t;
          if (diagonal_[b]) {
            pd = (T2_.blocks[b].array() > 0.0).all();
          } else {
            check_llt_[b].compute(T2_.blocks[b]);
            pd = check_llt_[b].info() == Eigen::Success;
          }
        }
        if (pd) {
          ApplyAdjoint(T2_, &e_);
          const double r = e_.head(k_).norm();
          if (r <= options_.infeasibility_certificate_tolerance) {
            *ray = T2_;
            *residual = r;
            return true;
          }
          break;  // a larger shift only adds to the residual
        }
        shift = shift == 0.0 ? 1e-16 * norm : 4.0 * shift;
      }
    }
    return false;
  }

 private:
  /// out += alpha * F_k (k = 0..m).
  void AddMatrix(int k, double alpha, BlockMatrix* out) const {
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
  /// out = sum_i F_i v_i.
  void ApplyA(const VectorXd& v, BlockMatrix* out) const {
    for (MatrixXd& blk : out->blocks) blk.setZero();
    for (int i = 0; i < m_; ++i) {
      if (v[i] != 0.0) AddMatrix(i + 1, v[i], out);
    }
  }
  /// out_i = tr(F_i B), B symmetric.
  void ApplyAdjoint(const BlockMatrix& B, VectorXd* out) const {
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
  /// Largest alpha with V + alpha dV >= 0 (infinity if none), given the Cholesky
  /// factors of V: alpha = -1 / lambda_min(L^-1 dV L^-T).
  double MaxStep(const BlockMatrix& V, const std::vector<Eigen::LLT<MatrixXd>>& llt,
                 const BlockMatrix& dV) {
    // Cheap test first: V + dV / tau positive definite means the full step is allowed.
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
    double alpha = std::numeric_limits<double>::infinity();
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
  /// Lower estimate of lambda_min(L^-1 dV L^-T) by Lanczos with full
  /// reorthogonalisation (at most kLanczosSteps matrix-vector products of 3 n^2 flops
  /// each instead of an O(n^3) eigenvalue decomposition): the smallest Ritz value minus
  /// its residual bound beta_k |s_k|, so the estimate errs towards shorter steps.
  double LanczosLambdaMin(int b, const Eigen::LLT<MatrixXd>& llt, const MatrixXd& dV) {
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
    const double bound =
        (k == n) ? 0.0 : beta * std::fabs(lanczos_eig_[b].eigenvectors()(k - 1, 0));
    return theta - bound;
  }
  /// Cholesky of V + alpha dV into llt (V unchanged); false if not positive definite.
  bool TryFactor(const BlockMatrix& V, double alpha, const BlockMatrix& dV,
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
  double LambdaMin(const BlockMatrix& V) {
    double lmin = std::numeric_limits<double>::infinity();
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
  /// Candidate dual ray from the current Y (tr(F_0 Y) = dobj > 0): Yr = Yh - sum_i F_i z_i
  /// with Yh = Y / dobj and G z = A*(Yh) (G_ij = tr(F_i F_j)), so A*(Yr) = 0 up to
  /// rounding; then Yr /= tr(F_0 Yr). True (ray_ holds Yr, residual = ||A*(Yr)||_2) when
  /// tr(F_0 Yr) > 0, Yr is positive definite (Cholesky per block) and the residual is
  /// below the certificate tolerance.
  bool ProjectedRay(double dobj, double* residual) {
    for (int b = 0; b < nb_; ++b) ray_.blocks[b] = Y_.blocks[b] / dobj;
    ray_z_ = aty_.head(k_) / dobj;
    ray_gram_.solveInPlace(ray_z_);
    e_.setZero();
    e_.head(k_) = ray_z_;
    ApplyA(e_, &AX_);
    for (int b = 0; b < nb_; ++b) ray_.blocks[b] -= AX_.blocks[b];
    const double t = Inner(F0_, ray_);
    if (!(t > 0.0)) return false;
    for (int b = 0; b < nb_; ++b) {
      ray_.blocks[b] /= t;
      if (diagonal_[b]) {
        if ((ray_.blocks[b].array() < 0.0).any()) return false;
      } else {
        check_llt_[b].compute(ray_.blocks[b]);
        if (check_llt_[b].info() != Eigen::Success) return false;
      }
    }
    ApplyAdjoint(ray_, &e_);
    *residual = e_.head(k_).norm();
    return *residual <= options_.infeasibility_certificate_tolerance;
  }
  /// Scaling matrices for the Schur complement: HKM (X^-1, Y); NT (D, D), D = W^-1.
  void ComputeScaling();
  /// Right-hand side for the current R_ (the complementarity part) and solve for dx_,
  /// then dX = A(dx) + P and dY from the direction's formula.
  void PredictorDirection();
  void CorrectorDirection(double sigma_mu);
  void RefineDual();

  const Problem& problem_;
  const SolverOptions& options_;
  const int m_;
  const int nb_;
  int total_dimension_ = 0;
  std::vector<bool> diagonal_;
  internal::SchurComplement schur_;
  BlockMatrix F0_, X_, Y_, Xinv_, P_, dX_, dY_, dXa_, dYa_, R_, T1_, T2_, AX_, D_, Ginv_, SP_;
  std::vector<Eigen::LLT<MatrixXd>> llt_x_, llt_y_, check_llt_;
  std::vector<Eigen::SelfAdjointEigenSolver<MatrixXd>> eig_;
  std::vector<VectorXd> sigma_nt_;
  static constexpr int kLanczosMinOrder = 40;
  bool exact_steps_ = false;  ///< eigenvalue decompositions instead of Lanczos (end game)
  static constexpr int kLanczosSteps = 30;
  static constexpr int kStallIterations = 5;
  std::vector<MatrixXd> lanczos_basis_;
  std::vector<VectorXd> lanczos_w_, lanczos_t_, lanczos_c_, lanczos_diag_, lanczos_sub_;
  std::vector<Eigen::SelfAdjointEigenSolver<MatrixXd>> lanczos_eig_;
  VectorXd x_, dx_, dxa_, rhs_, aty_, d_, e_, best_x_;
  BlockMatrix best_X_, best_Y_;
  // Gram matrix G_ij = tr(F_i F_j) for the dual feasibility restoration (m <= 3000).
  bool have_gram_ = false;
  Eigen::LLT<MatrixXd> gram_;
  BlockMatrix dY_restore_;
  /// Projected dual ray (ProjectedRay) and its residual; ray_found_ when it was accepted.
  /// Screen for the projected-ray test: ||A*(Y)|| / tr(F_0 Y) (leading k_ constraints).
  static constexpr double kRayScreen = 1e-2;
  /// Below this ratio a halving ray ratio counts as progress.
  static constexpr double kRayRatio = 1e-4;
  /// CleanDualRay: eigenvalues below this fraction of the largest are dropped from the
  /// factor; Gauss-Newton steps; largest Jacobian (rows x unknowns) it forms.
  static constexpr double kCleanupRank = 1e-10;
  static constexpr int kCleanupSteps = 10;
  static constexpr long kCleanupMaxEntries = 250000;
  const int k_;
  Eigen::LLT<MatrixXd> ray_gram_;
  bool have_ray_gram_ = false;
  VectorXd ray_z_;
  BlockMatrix ray_;
  double ray_residual_ = 0.0;
  bool ray_found_ = false;
  double norm_f0_ = 0.0, norm_c_ = 0.0, max_abs_f0_ = 0.0, max_abs_c_ = 0.0;
};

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
      D_.blocks[b].noalias() = ginv * ginv.transpose();
    }
  }
}

// M dx = rhs with rhs_i = tr(F_i (Rhs - S(P))) - d_i where S(P) = sym(X^-1 P Y) (HKM) or
// D P D (NT) and Rhs the complementarity term; the caller stores Rhs - S(P) in R_.
void InteriorPoint::PredictorDirection() {
  // Predictor: Rhs = -Y, so rhs = -c - tr(F_i S(P)).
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
      SP_.blocks[b].noalias() = D_.blocks[b] * T1_.blocks[b];
    }
    R_.blocks[b] = -SP_.blocks[b];
  }
  ApplyAdjoint(R_, &rhs_);
  rhs_ -= problem_.c;
  schur_.Solve(&rhs_);
  dx_ = rhs_;
  ApplyA(dx_, &dX_);
  for (int b = 0; b < nb_; ++b) {
    dX_.blocks[b] += P_.blocks[b];
    if (diagonal_[b]) {
      dY_.blocks[b] = -Y_.blocks[b] - dX_.blocks[b].cwiseProduct(D_.blocks[b]);
    } else if (options_.direction == SearchDirection::kHkm) {
      T1_.blocks[b].noalias() = dX_.blocks[b] * Y_.blocks[b];
      T2_.blocks[b].noalias() = Xinv_.blocks[b] * T1_.blocks[b];
      dY_.blocks[b] = -Y_.blocks[b] - 0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
    } else {
      T1_.blocks[b].noalias() = dX_.blocks[b] * D_.blocks[b];
      dY_.blocks[b] = -Y_.blocks[b];
      dY_.blocks[b].noalias() -= D_.blocks[b] * T1_.blocks[b];
    }
  }
  RefineDual();
}

// Corrector with target sigma mu and Mehrotra's second-order term dXa dYa:
// HKM: dY = sym(sigma mu X^-1 - Y - X^-1 (dXa dYa + dX Y));
// NT:  dY = Ginv' L_S^-1(sigma mu I - S^2 - sym(dX~ dY~)) Ginv - D dX D with the scaled
//      predictor steps dX~ = Ginv dXa Ginv', dY~ = G' dYa G, L_S(H) = (S H + H S) / 2.
void InteriorPoint::CorrectorDirection(double sigma_mu) {
  // R_ = complementarity right-hand side (without the dX terms).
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
      // dX~ = Ginv dXa Ginv' = gt' dXa gt ; dY~ = G' dYa G with G = Lx V S^-1/2, i.e.
      // G' dYa G = S^-1/2 V' Lx' dYa Lx V S^-1/2 = S^-1 (gt^-1 ...) : use G = X gt S^-1.
      // (G = Lx V S^-1/2 and gt = Lx^-T V S^1/2, so X gt = Lx V S^1/2 = G S.)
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
      r.noalias() = gt * t1;  // Ginv' R~ Ginv
    }
  }
  // rhs = A*(R - S(P)) - d (the -Y in R supplies -(c - d)); dY_ is the scratch here.
  for (int b = 0; b < nb_; ++b) {
    dY_.blocks[b] = R_.blocks[b] - SP_.blocks[b];
  }
  ApplyAdjoint(dY_, &rhs_);
  rhs_ -= d_;
  schur_.Solve(&rhs_);
  dx_ = rhs_;
  ApplyA(dx_, &dX_);
  for (int b = 0; b < nb_; ++b) {
    dX_.blocks[b] += P_.blocks[b];
    if (diagonal_[b]) {
      dY_.blocks[b] = R_.blocks[b] - dX_.blocks[b].cwiseProduct(D_.blocks[b]);
    } else if (options_.direction == SearchDirection::kHkm) {
      T1_.blocks[b].noalias() = dX_.blocks[b] * Y_.blocks[b];
      T2_.blocks[b].noalias() = Xinv_.blocks[b] * T1_.blocks[b];
      dY_.blocks[b] = R_.blocks[b] - 0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
    } else {
      T1_.blocks[b].noalias() = dX_.blocks[b] * D_.blocks[b];
      dY_.blocks[b] = R_.blocks[b];
      dY_.blocks[b].noalias() -= D_.blocks[b] * T1_.blocks[b];
    }
  }
  RefineDual();
}

// The direction must satisfy tr(F_i dY) = d_i. Rounding in M (whose condition grows
// like 1/mu^2) breaks this near the optimum; refine against the operator itself:
// e = d - A*(dY), M delta = -e, dx += delta, dX += A(delta), dY -= S(A(delta)).
void InteriorPoint::RefineDual() {
  double previous = std::numeric_limits<double>::infinity();
  for (int round = 0; round < 2; ++round) {
    ApplyAdjoint(dY_, &e_);
    e_ = d_ - e_;
    const double r = e_.norm();
    if (!(r < 0.5 * previous) ||
        r <= 1e-2 * options_.dual_infeasibility_tolerance * (1.0 + norm_c_)) {
      return;
    }
    previous = r;
    // dY = R - S(dX) with dX = A(dx) + P, so A*(dY) changes by -M delta when dx
    // changes by delta: delta = -M^-1 e.
    schur_.Solve(&e_);
    dx_ -= e_;
    ApplyA(e_, &AX_);
    for (int b = 0; b < nb_; ++b) {
      dX_.blocks[b] -= AX_.blocks[b];
      if (diagonal_[b]) {
        dY_.blocks[b] += AX_.blocks[b].cwiseProduct(D_.blocks[b]);
      } else if (options_.direction == SearchDirection::kHkm) {
        T1_.blocks[b].noalias() = AX_.blocks[b] * Y_.blocks[b];
        T2_.blocks[b].noalias() = Xinv_.blocks[b] * T1_.blocks[b];
        dY_.blocks[b] += 0.5 * (T2_.blocks[b] + T2_.blocks[b].transpose());
      } else {
        T1_.blocks[b].noalias() = AX_.blocks[b] * D_.blocks[b];
        dY_.blocks[b].noalias() += D_.blocks[b] * T1_.blocks[b];
      }
    }
  }
}

SolverSummary InteriorPoint::Run(Solution* solution) {
  const Clock::time_point start = Clock::now();
  SolverSummary summary;
  summary.direction = options_.direction;
  summary.schur_factorization_used = schur_.used();
  summary.schur_density = schur_.density();
  summary.num_variables = m_;
  summary.total_dimension = total_dimension_;
  const double n = static_cast<double>(total_dimension_);

  // Starting point (CSDP's): x = 0, Y = 10 alpha I, X = 10 beta I with
  // alpha = n max_i (1 + |c_i|) / (1 + ||F_i||_F), beta = (1 + max(max_i ||F_i||, ||F_0||)) / sqrt(n).
  double alpha0 = 0.0, max_norm = norm_f0_;
  for (int i = 0; i < m_; ++i) {
    double s = 0.0;
    for (const Entry& e : problem_.constraint_matrices[i + 1]) {
      s += (e.row == e.col ? 1.0 : 2.0) * e.value * e.value;
    }
    const double fi = std::sqrt(s);
    max_norm = std::max(max_norm, fi);
    alpha0 = std::max(alpha0, n * (1.0 + std::fabs(problem_.c[i])) / (1.0 + fi));
  }
  const double beta0 = (1.0 + max_norm) / std::sqrt(n);
  if (alpha0 == 0.0) alpha0 = 1.0;
  for (int b = 0; b < nb_; ++b) {
    if (diagonal_[b]) {
      X_.blocks[b].setConstant(10.0 * beta0);
      Y_.blocks[b].setConstant(10.0 * alpha0);
    } else {
      X_.blocks[b].setIdentity();
      X_.blocks[b] *= 10.0 * beta0;
      Y_.blocks[b].setIdentity();
      Y_.blocks[b] *= 10.0 * alpha0;
    }
  }
  x_.setZero();
  if (!TryFactor(X_, 0.0, X_, &llt_x_) || !TryFactor(Y_, 0.0, Y_, &llt_y_)) {
    summary.status = SolverStatus::kNumericalError;
    summary.message = "the starting point is not positive definite";
    return summary;
  }

  double alpha_p = 0.0, alpha_d = 0.0, sigma = 0.0;
  double best_measure = std::numeric_limits<double>::infinity();
  // The last certificate's margin; rounding_level when it was refused.
  double certificate_margin = 0.0;
  bool rounding_level = false;
  double best_scaled = std::numeric_limits<double>::infinity();
  double best_dinf = std::numeric_limits<double>::infinity();
  int best_iteration = 0;
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  double previous_ray_ratio = kInfinity;
  double stall_mark = std::numeric_limits<double>::infinity();
  int stall_iteration = -1;
  SolverStatus status = SolverStatus::kNotRun;
  std::string message;
  double pobj = 0.0, dobj = 0.0, rel_gap = 0.0, rel_p = 0.0, rel_d = 0.0;
  if (options_.verbosity > 0) fmt::print(stderr, "{}\n", internal::LogHeader());

  for (int iter = 0;; ++iter) {
    // Residuals: P = A(x) - F_0 - X (primal), d = c - A*(Y) (dual).
    ApplyA(x_, &AX_);
    for (int b = 0; b < nb_; ++b) P_.blocks[b] = AX_.blocks[b] - F0_.blocks[b] - X_.blocks[b];
    ApplyAdjoint(Y_, &aty_);
    d_ = problem_.c - aty_;
    // Dual feasibility restoration: near the optimum rounding in the HKM/NT formulas
    // lets tr(F_i Y) drift from c_i. Y + sum_i F_i z_i with G z = d restores it exactly
    // (G_ij = tr(F_i F_j)); kept only if Y stays positive definite.
    if (have_gram_ && d_.norm() <= 1e-4 * (1.0 + norm_c_) && d_.norm() > 0.0) {
      e_ = gram_.solve(d_);
      ApplyA(e_, &dY_restore_);
      const bool restore_ok = TryFactor(Y_, 1.0, dY_restore_, &llt_y_);
      if (restore_ok) {
        for (int b = 0; b < nb_; ++b) Y_.blocks[b] += dY_restore_.blocks[b];
        ApplyAdjoint(Y_, &aty_);
        d_ = problem_.c - aty_;
      } else {
        TryFactor(Y_, 0.0, dY_restore_, &llt_y_);
      }
    }
    pobj = problem_.c.dot(x_);
    dobj = Inner(F0_, Y_);
    const double mu = Inner(X_, Y_) / n;
    rel_gap = std::fabs(pobj - dobj) / (1.0 + std::fabs(pobj) + std::fabs(dobj));
    rel_p = Norm(P_) / (1.0 + norm_f0_);
    rel_d = d_.norm() / (1.0 + norm_c_);
    // Best iterate so far, in units of the tolerances (restored at the end if the run
    // ends worse, as CSDP does).
    const double scaled = std::max({rel_gap / options_.relative_gap_tolerance,
                                    rel_p / options_.primal_infeasibility_tolerance,
                                    rel_d / options_.dual_infeasibility_tolerance});
    if (scaled < best_scaled) {
      best_scaled = scaled;
      best_x_ = x_;
      for (int b = 0; b < nb_; ++b) {
        best_X_.blocks[b] = X_.blocks[b];
        best_Y_.blocks[b] = Y_.blocks[b];
      }
    }
    best_dinf = std::min(best_dinf, rel_d);
    // Near the end, step lengths decide whether the tolerances are met: compute them exactly.
    exact_steps_ = best_scaled < 1e4;
    IterationLog row;
    row.iteration = iter;
    row.primal_objective = pobj;
    row.dual_objective = dobj;
    row.relative_gap = rel_gap;
    row.primal_infeasibility = rel_p;
    row.dual_infeasibility = rel_d;
    row.mu = mu;
    row.primal_step = alpha_p;
    row.dual_step = alpha_d;
    row.sigma = sigma;
    row.seconds = Seconds(start, Clock::now());
    summary.log.push_back(row);
    if (options_.verbosity > 0) fmt::print(stderr, "{}\n", internal::FormatLogRow(row));
    summary.iterations = iter;

    if (!std::isfinite(pobj) || !std::isfinite(dobj) || !std::isfinite(mu)) {
      status = SolverStatus::kNumericalError;
      message = "the iterates are not finite";
      break;
    }
    if (rel_gap <= options_.relative_gap_tolerance &&
        rel_p <= options_.primal_infeasibility_tolerance &&
        rel_d <= options_.dual_infeasibility_tolerance) {
      status = SolverStatus::kSolved;
      message = "relative gap and infeasibilities below the tolerances";
      break;
    }
    // Ratio tests (CSDP-style). Y / tr(F_0 Y) approaches a dual ray when the primal is
    // infeasible; x / (-c'x) a primal ray when the dual is infeasible.
    // Each certificate must also prove a margin above rounding (MeaningfulMargin);
    // otherwise the run ends undecided. Returns whether the certificate is a verdict.
    auto decide = [&](double margin, double scale, SolverStatus verdict, const char* found,
                      const char* what) {
      certificate_margin = margin;
      if (MeaningfulMargin(margin, scale, options_.certificate_margin_tolerance)) {
        status = verdict;
        message = found;
        return true;
      }
      rounding_level = true;
      status = SolverStatus::kInsufficientProgress;
      message = RoundingLevelMessage(what, margin, scale);
      return false;
    };
    if (dobj > 0.0 && aty_.head(k_).norm() / dobj <= options_.infeasibility_certificate_tolerance) {
      decide(dobj / Trace(Y_), norm_f0_, SolverStatus::kPrimalInfeasible,
             "dual ray found: Y >= 0, tr(F_i Y) ~ 0, tr(F_0 Y) = 1", "dual ray, 1 / tr(Y)");
      break;
    }
    // Projected ray: once tr(F_0 Y) has grown large against ||A*(Y)|| (the dual objective
    // grows while Y stays nearly dual feasible), Y / tr(F_0 Y) minus its projection onto
    // span(F_i) is an exact-residual candidate ray; accepted if it stays PSD.
    if (dobj > 0.0 && have_ray_gram_ && aty_.head(k_).norm() / dobj <= kRayScreen &&
        ProjectedRay(dobj, &ray_residual_)) {
      ray_found_ = decide(1.0 / Trace(ray_), norm_f0_, SolverStatus::kPrimalInfeasible,
                          "dual ray found (projected): Y >= 0, tr(F_i Y) ~ 0, tr(F_0 Y) = 1",
                          "projected dual ray, 1 / tr(Y)");
      break;
    }
    if (pobj < 0.0) {
      for (int b = 0; b < nb_; ++b) T1_.blocks[b] = F0_.blocks[b] + P_.blocks[b];
      if (Norm(T1_) / (-pobj) <= options_.infeasibility_certificate_tolerance) {
        decide(-pobj / x_.norm(), norm_c_, SolverStatus::kDualInfeasible,
               "primal ray found: sum F_i x_i >= 0 (to the residual), c'x = -1",
               "primal ray, 1 / ||x||_2");
        break;
      }
    }
    const double measure = std::max({rel_gap, rel_p, rel_d});
    if (measure < 0.5 * best_measure) {
      best_measure = measure;
      best_iteration = iter;
    }
    if (iter >= options_.max_iterations) {
      status = SolverStatus::kMaxIterations;
      message = fmt::format("{} iterations", options_.max_iterations);
      break;
    }
    if (Seconds(start, Clock::now()) > options_.max_time_seconds) {
      status = SolverStatus::kMaxTime;
      message = fmt::format("{} s", options_.max_time_seconds);
      break;
    }
    // A dual ray in the making (tr(F_0 Y) growing, ||A*(Y)|| / tr(F_0 Y) below the screen
    // and at least halving per iteration) counts as progress: the ratio test above is
    // about to decide, which is cheaper than the phase-1 solve.
    const double ray_ratio = dobj > 0.0 ? aty_.head(k_).norm() / dobj : kInfinity;
    if (ray_ratio <= kRayRatio && ray_ratio < 0.5 * previous_ray_ratio) best_iteration = iter;
    previous_ray_ratio = ray_ratio;
    if (iter - best_iteration > 10) {
      status = SolverStatus::kInsufficientProgress;
      message = "the residuals did not halve in 10 iterations";
      break;
    }
    // End-game stall (CSDP's "stuck" exits): once the best iterate meets the reduced
    // tolerances, kStallIterations iterations without halving the scaled measure end the
    // run (the best iterate is returned below, so the status becomes AlmostSolved).
    // The count starts at the first iterate that meets the reduced tolerances.
    const bool reduced_met = rel_gap <= options_.reduced_relative_gap_tolerance &&
                             rel_p <= options_.reduced_infeasibility_tolerance &&
                             rel_d <= options_.reduced_infeasibility_tolerance;
    if ((reduced_met && stall_iteration < 0) ||
        (stall_iteration >= 0 && scaled < 0.5 * stall_mark)) {
      stall_mark = scaled;
      stall_iteration = iter;
    }
    if (stall_iteration >= 0 && iter - stall_iteration >= kStallIterations) {
      status = SolverStatus::kInsufficientProgress;
      message = fmt::format("no progress in the last {} iterations of the end game",
                            kStallIterations);
      break;
    }

    // Schur complement.
    Clock::time_point t0 = Clock::now();
    ComputeScaling();
    if (options_.direction == SearchDirection::kHkm) {
      schur_.Form(Xinv_, Y_);
    } else {
      schur_.Form(D_, D_);
    }
    Clock::time_point t1 = Clock::now();
    summary.schur_seconds += Seconds(t0, t1);
    const bool factored = schur_.Factor(&summary.factorization_retries);
    Clock::time_point t2 = Clock::now();
    summary.factorization_seconds += Seconds(t1, t2);
    if (!factored) {
      status = SolverStatus::kNumericalError;
      message = "the Schur complement could not be factored, even regularised";
      break;
    }

    // Predictor (sigma = 0), then the Mehrotra corrector.
    PredictorDirection();
    for (int b = 0; b < nb_; ++b) {
      dXa_.blocks[b] = dX_.blocks[b];
      dYa_.blocks[b] = dY_.blocks[b];
    }
    dxa_ = dx_;
    const double max_p = MaxStep(X_, llt_x_, dXa_);
    const double max_d = MaxStep(Y_, llt_y_, dYa_);
    const double ap = std::min(1.0, max_p);
    const double ad = std::min(1.0, max_d);
    const double tau = options_.step_fraction_to_boundary;
    // Near the end, the predictor point itself may meet the tolerances: take it (the
    // next iteration's residual test decides). Avoids corrector steps on an M whose
    // condition has grown like 1/mu^2.
    if (best_scaled < 1e4) {
      const double apc = std::min(1.0, tau * max_p);
      const double adc = std::min(1.0, tau * max_d);
      ApplyAdjoint(dYa_, &e_);
      const double pobj_c = pobj + apc * problem_.c.dot(dxa_);
      const double dobj_c = dobj + adc * Inner(F0_, dYa_);
      const double gap_c =
          std::fabs(pobj_c - dobj_c) / (1.0 + std::fabs(pobj_c) + std::fabs(dobj_c));
      const double p_c = (1.0 - apc) * rel_p;
      const double d_c = (d_ - adc * e_).norm() / (1.0 + norm_c_);
      if (gap_c <= options_.relative_gap_tolerance &&
          p_c <= options_.primal_infeasibility_tolerance &&
          d_c <= options_.dual_infeasibility_tolerance &&
          TryFactor(X_, apc, dXa_, &llt_x_) && TryFactor(Y_, adc, dYa_, &llt_y_)) {
        x_ += apc * dxa_;
        for (int b = 0; b < nb_; ++b) {
          X_.blocks[b] += apc * dXa_.blocks[b];
          Y_.blocks[b] += adc * dYa_.blocks[b];
        }
        alpha_p = apc;
        alpha_d = adc;
        sigma = 0.0;
        summary.step_seconds += Seconds(t2, Clock::now());
        continue;
      }
      // Restore the factors of the current point if a test factorisation replaced them.
      TryFactor(X_, 0.0, dXa_, &llt_x_);
      TryFactor(Y_, 0.0, dYa_, &llt_y_);
    }
    const double mu_aff = (Inner(X_, Y_) + ap * Inner(dXa_, Y_) + ad * Inner(X_, dYa_) +
                           ap * ad * Inner(dXa_, dYa_)) / n;
    sigma = std::clamp(std::pow(std::max(mu_aff, 0.0) / mu, 3.0), 0.0, 1.0);
    if (options_.centering == CenteringRule::kAdaptive) {
      // CSDP's rule: aim at the predictor's mu_plus (at most 0.9 mu) until both
      // residuals are within a tenth of the tolerances, then mu * gamma^(alpha_p + alpha_d)
      // after good steps; once feasible, at most mu / 2. More centring than Mehrotra's
      // sigma^3 keeps M better conditioned near the end.
      const double apt = std::min(1.0, tau * max_p), adt = std::min(1.0, tau * max_d);
      double muplus = (Inner(X_, Y_) + apt * Inner(dXa_, Y_) + adt * Inner(X_, dYa_) +
                       apt * adt * Inner(dXa_, dYa_)) / n;
      if (muplus < 0.0) muplus = mu / 2;
      const double gamma = muplus / mu;
      const bool feasible = rel_p < 0.1 * options_.primal_infeasibility_tolerance &&
                            rel_d < 0.1 * options_.dual_infeasibility_tolerance;
      double target;
      if (feasible && alpha_p > 0.2 && alpha_d > 0.2 && gamma < 1.0 && alpha_p + alpha_d > 1.0) {
        target = mu * std::pow(gamma, alpha_p + alpha_d);
      } else {
        target = std::min(muplus, 0.9 * mu);
      }
      if (rel_p < 0.9 * options_.primal_infeasibility_tolerance &&
          rel_d < 0.9 * options_.dual_infeasibility_tolerance && target > mu / 2) {
        target = mu / 2;
      }
      sigma = target / mu;
    }
    CorrectorDirection(sigma * mu);
    if (!dx_.allFinite()) {
      status = SolverStatus::kNumericalError;
      message = "the search direction is not finite";
      break;
    }
    alpha_p = std::min(1.0, tau * MaxStep(X_, llt_x_, dX_));
    alpha_d = std::min(1.0, tau * MaxStep(Y_, llt_y_, dY_));
    // Do not let the dual residual grow far above the best seen (CSDP's safeguard):
    // rounding in the direction can otherwise undo dual feasibility near the end.
    {
      ApplyAdjoint(dY_, &e_);
      double limit = 100.0 * best_dinf;
      if (iter < 10 || rel_d > 0.01) limit = 1000.0 * rel_d;
      limit = std::max(limit, options_.dual_infeasibility_tolerance);
      for (int k = 0; k < 15 && (d_ - alpha_d * e_).norm() / (1.0 + norm_c_) > limit; ++k) {
        alpha_d *= 0.8;
      }
    }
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
    if (shrink >= 30) {
      // Restore the factors of the current point and stop.
      TryFactor(X_, 0.0, dX_, &llt_x_);
      TryFactor(Y_, 0.0, dY_, &llt_y_);
      status = SolverStatus::kNumericalError;
      message = "no positive definite step along the search direction";
      summary.step_seconds += Seconds(t2, Clock::now());
      break;
    }
    x_ += alpha_p * dx_;
    for (int b = 0; b < nb_; ++b) {
      X_.blocks[b] += alpha_p * dX_.blocks[b];
      Y_.blocks[b] += alpha_d * dY_.blocks[b];
    }
    summary.step_seconds += Seconds(t2, Clock::now());
  }

  // Outcome: an undecided run returns the best iterate seen.
  const bool verdict = status == SolverStatus::kSolved || IsInfeasible(status);
  if (!verdict && std::isfinite(best_scaled)) {
    const double scaled_now = std::max({rel_gap / options_.relative_gap_tolerance,
                                        rel_p / options_.primal_infeasibility_tolerance,
                                        rel_d / options_.dual_infeasibility_tolerance});
    if (!(scaled_now <= best_scaled)) {
      x_ = best_x_;
      for (int b = 0; b < nb_; ++b) {
        X_.blocks[b] = best_X_.blocks[b];
        Y_.blocks[b] = best_Y_.blocks[b];
      }
      ApplyA(x_, &AX_);
      for (int b = 0; b < nb_; ++b) P_.blocks[b] = AX_.blocks[b] - F0_.blocks[b] - X_.blocks[b];
      ApplyAdjoint(Y_, &aty_);
      d_ = problem_.c - aty_;
      pobj = problem_.c.dot(x_);
      dobj = Inner(F0_, Y_);
      rel_gap = std::fabs(pobj - dobj) / (1.0 + std::fabs(pobj) + std::fabs(dobj));
      rel_p = Norm(P_) / (1.0 + norm_f0_);
      rel_d = d_.norm() / (1.0 + norm_c_);
      message += "; returning the best iterate";
    }
  }
  summary.primal_objective = pobj;
  summary.dual_objective = dobj;
  summary.relative_gap = rel_gap;
  summary.primal_infeasibility = rel_p;
  summary.dual_infeasibility = rel_d;
  if (!verdict && !rounding_level &&
      rel_gap <= options_.reduced_relative_gap_tolerance &&
      rel_p <= options_.reduced_infeasibility_tolerance &&
      rel_d <= options_.reduced_infeasibility_tolerance) {
    message = fmt::format("{} ({}); the reduced tolerances are met", ToString(status), message);
    status = SolverStatus::kAlmostSolved;
  }
  summary.status = status;
  summary.message = message;
  summary.certificate_margin = certificate_margin;

  // DIMACS errors (docs/sdp-solver.md), in SDPA form.
  const double den = 1.0 + std::fabs(pobj) + std::fabs(dobj);
  summary.dimacs_errors[0] = d_.norm() / (1.0 + max_abs_c_);
  summary.dimacs_errors[1] = std::max(0.0, -LambdaMin(Y_)) / (1.0 + max_abs_c_);
  summary.dimacs_errors[2] = Norm(P_) / (1.0 + max_abs_f0_);
  summary.dimacs_errors[3] = std::max(0.0, -LambdaMin(X_)) / (1.0 + max_abs_f0_);
  summary.dimacs_errors[4] = (pobj - dobj) / den;
  summary.dimacs_errors[5] = Inner(X_, Y_) / den;

  if (solution != nullptr) {
    solution->x = x_;
    solution->X = X_;
    solution->Y = Y_;
    if (status == SolverStatus::kPrimalInfeasible) {
      if (ray_found_) {
        solution->Y = ray_;
      } else {
        for (MatrixXd& blk : solution->Y.blocks) blk /= dobj;
      }
    } else if (status == SolverStatus::kDualInfeasible) {
      solution->x /= -pobj;
    }
  }
  if (status == SolverStatus::kPrimalInfeasible) {
    // ||(tr(F_i Yhat))_i||_2 with Yhat = Y / tr(F_0 Y) (Yhat >= 0 exactly), or the
    // projected ray's.
    summary.certificate_residual = ray_found_ ? ray_residual_ : aty_.head(k_).norm() / dobj;
  } else if (status == SolverStatus::kDualInfeasible) {
    // max(0, -lambda_min(sum F_i xhat_i)) with xhat = x / (-c'x).
    ApplyA(x_, &AX_);
    for (MatrixXd& blk : AX_.blocks) blk /= -pobj;
    summary.certificate_residual = std::max(0.0, -LambdaMin(AX_));
  }
  summary.total_seconds = Seconds(start, Clock::now());
  return summary;
}

}  // namespace


namespace {

/// Phase-1 problem for a suspected primal infeasibility (docs/sdp-solver.md):
///   min t  s.t.  sum_i F_i x_i + t I - F_0 >= 0      (strictly feasible for large t)
///   max tr(F_0 Y)  s.t.  tr(F_i Y) = 0, tr(Y) = 1, Y >= 0.
/// An optimal value t* > 0 proves the original primal infeasible, and the dual optimum
/// Y* (tr(F_i Y*) = 0, tr(F_0 Y*) = t* > 0) is the certificate.
Problem PhaseOneProblem(const Problem& problem) {
  Problem aux;
  aux.blocks = problem.blocks;
  const int m = problem.num_variables();
  aux.c = Eigen::VectorXd::Zero(m + 1);
  aux.c[m] = 1.0;
  aux.constraint_matrices = problem.constraint_matrices;
  aux.constraint_matrices.emplace_back();
  for (size_t b = 0; b < problem.blocks.size(); ++b) {
    for (int k = 0; k < problem.blocks[b].size; ++k) {
      aux.constraint_matrices.back().push_back(Entry{static_cast<int>(b), k, k, 1.0});
    }
  }
  return aux;
}

}  // namespace

SolverSummary Solve(const Problem& problem, const SolverOptions& options, Solution* solution) {
  std::string error;
  if (!problem.IsValid(&error)) throw std::invalid_argument("sdp::Solve: invalid problem: " + error);
  if (!options.IsValid(&error)) throw std::invalid_argument("sdp::Solve: invalid options: " + error);
  // The sparse path (design/sdp/chordal.cc): large sparse blocks split into cliques.
  const internal::ChordalPlan plan = internal::PlanChordal(problem, options);
  if (!plan.trees.empty()) return internal::SolveChordal(problem, options, plan, solution);
  SolverSummary summary;
  summary.sparse_path = plan.reason;
  {
    InteriorPoint ipm(problem, options);
    summary = ipm.Run(solution);
  }
  // The ratio tests can stall short of their tolerance on a primal infeasible problem
  // (the iterates grow too slowly). When the method stopped without a verdict while the
  // primal residual stayed large and tr(F_0 Y) grew, solve the phase-1 problem.
  const bool undecided = summary.status == SolverStatus::kInsufficientProgress ||
                         summary.status == SolverStatus::kMaxIterations ||
                         summary.status == SolverStatus::kNumericalError;
  if (undecided && summary.primal_infeasibility > options.reduced_infeasibility_tolerance &&
      summary.iterations < options.max_iterations) {
    const Problem aux = PhaseOneProblem(problem);
    SolverOptions aux_options = options;
    aux_options.max_iterations = options.max_iterations - summary.iterations;
    Solution aux_solution;
    if (options.verbosity > 0) fmt::print(stderr, "phase 1: min t s.t. sum F_i x_i + t I - F_0 >= 0\n");
    InteriorPoint ipm(aux, aux_options, problem.num_variables());
    SolverSummary s1 = ipm.Run(&aux_solution);
    summary.phase_one_ran = true;
    summary.phase_one_status = s1.status;
    summary.phase_one_iterations = s1.iterations;
    summary.iterations += s1.iterations;
    summary.schur_seconds += s1.schur_seconds;
    summary.factorization_seconds += s1.factorization_seconds;
    summary.step_seconds += s1.step_seconds;
    summary.total_seconds += s1.total_seconds;
    summary.factorization_retries += s1.factorization_retries;
    const int offset = static_cast<int>(summary.log.size());
    for (IterationLog row : s1.log) {
      row.iteration += offset;
      summary.log.push_back(row);
    }
    // Either a phase-1 iterate already passed a ray test on the original constraints
    // (aux_solution.Y is that ray, tr(F_0 Y) = 1), or the optimum Y* with
    // t* = tr(F_0 Y*) > 0 gives Y* / t*. The residual is recomputed here from the original
    // problem's data.
    const bool ray = s1.status == SolverStatus::kPrimalInfeasible;
    const double t = ray ? 1.0 : s1.dual_objective;
    if (ray || (IsSolutionUsable(s1.status) &&
                t > 0.0 && s1.primal_objective > 0.0)) {
      // Certificate Yhat = Y / t.
      const double r = ipm.RayResidual(aux_solution.Y, t);
      // The phase-1 dual residual is relative to (1 + ||c||) = 2, so dividing by a small
      // t* can leave Y* / t* just above the certificate tolerance: clean it up, but only
      // when t* is above rounding. A certificate with tr(F_0 Y) = 1 proves
      // lambda_min(sum F_i x_i - F_0) <= -1 / tr(Y) for every x, and tr(Y* / t*) = 1 / t*:
      // with t* ~ 1e-16 ||F_0|| that margin is the data's rounding, and on weakly feasible
      // problems the cleanup would turn such a phase-1 optimum into a "certificate".
      const double norm_f0 = ipm.norm_f0();
      BlockMatrix cleaned;
      double rc = 0.0;
      const bool clean = !ray && r > options.infeasibility_certificate_tolerance &&
                         t > options.certificate_margin_tolerance * (1.0 + norm_f0) &&
                         ipm.CleanDualRay(aux_solution.Y, &cleaned, &rc) &&
                         (rc = ipm.RayResidual(cleaned, 1.0)) <= options.infeasibility_certificate_tolerance;
      // The margin 1 / tr(Yhat) (MeaningfulMargin), as for the main run's certificates.
      const double margin = 1.0 / (clean ? Trace(cleaned) : Trace(aux_solution.Y) / t);
      const bool passes = r <= options.infeasibility_certificate_tolerance || clean;
      if (passes && !MeaningfulMargin(margin, norm_f0, options.certificate_margin_tolerance)) {
        summary.status = SolverStatus::kInsufficientProgress;
        summary.certificate_margin = margin;
        summary.message += "; phase 1: " + RoundingLevelMessage("dual ray, 1 / tr(Y)", margin, norm_f0);
      } else if (passes) {
        summary.certificate_margin = margin;
        summary.status = SolverStatus::kPrimalInfeasible;
        summary.message =
            ray ? "phase 1: dual ray Y >= 0, tr(F_i Y) ~ 0, tr(F_0 Y) = 1 (ratio test)"
                : fmt::format("phase 1: min t = {:.6g} > 0; dual ray Y >= 0, tr(F_i Y) ~ 0, "
                              "tr(F_0 Y) = 1{}", t,
                              clean ? fmt::format(" (cleaned up from residual {:.2e})", r)
                                    : std::string());
        summary.certificate_residual = clean ? rc : r;
        if (solution != nullptr) {
          if (clean) {
            solution->Y = cleaned;
          } else {
            solution->Y = aux_solution.Y;
            for (Eigen::MatrixXd& blk : solution->Y.blocks) blk /= t;
          }
        }
      } else {
        summary.message += fmt::format("; phase 1 gave t = {:.3g} > 0 but the ray residual {:.2e} "
                                       "exceeds the certificate tolerance", t, r);
      }
    } else {
      summary.message += fmt::format("; phase 1 ended {} with t = {:.3g}", ToString(s1.status),
                                     s1.primal_objective);
      if (s1.certificate_margin > 0.0) {
        summary.certificate_margin = s1.certificate_margin;
        summary.message += " (" + s1.message + ")";
      }
    }
  }
  return summary;
}

double EstimateWorkspaceBytes(const Problem& problem) {
  double block_entries = 4.0;  // phase 1's extra 2 x 2 block
  for (const BlockStructure& b : problem.blocks) {
    const double s = b.size;
    block_entries += b.type == BlockType::kDiagonal ? s : s * s;
  }
  const double m = problem.num_variables() + 1.0;
  return 8.0 * (26.0 * block_entries + 5.0 * m * m);
}

}  // namespace rampart::sdp
