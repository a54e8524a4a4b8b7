// Infeasibility stage of the interior-point solver (docs/sdp-solver.md, "Infeasibility
// detection"): the ratio tests on the iterates, the projected dual ray, the certificate
// margin, the phase-1 problem and the clean-up of its ray.
#include <algorithm>
#include <cmath>

#include <Eigen/QR>
#include <fmt/format.h>

#include "interior_point.h"

namespace rampart::sdp::internal {

using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string RoundingLevelMessage(const char* what, double margin, double scale) {
  return fmt::format("infeasible only at rounding level: margin {:.3e} ({}; relative {:.3e})",
                     margin, what, margin / (1.0 + scale));
}

// Ratio tests (CSDP-style). Y / tr(F_0 Y) approaches a dual ray when the primal is
// infeasible; x / (-c'x) a primal ray when the dual is infeasible. Each certificate must
// also prove a margin above rounding (Decide). Any certificate found ends the run.
std::optional<Termination> InteriorPoint::CheckCertificates() {
  const double dobj = measures_.dual_objective, pobj = measures_.primal_objective;
  if (dobj > 0.0 && aty_.head(k_).norm() / dobj <= options_.infeasibility_certificate_tolerance) {
    return Decide(dobj / Trace(Y_), norm_f0_, SolverStatus::kPrimalInfeasible,
                  "dual ray found: Y >= 0, tr(F_i Y) ~ 0, tr(F_0 Y) = 1", "dual ray, 1 / tr(Y)");
  }
  // Projected ray: once tr(F_0 Y) has grown large against ||A*(Y)|| (the dual objective
  // grows while Y stays nearly dual feasible), Y / tr(F_0 Y) minus its projection onto
  // span(F_i) is an exact-residual candidate ray; accepted if it stays PSD.
  if (dobj > 0.0 && have_ray_gram_ && aty_.head(k_).norm() / dobj <= kRayScreen &&
      ProjectedRay(dobj, &ray_residual_)) {
    Termination end = Decide(1.0 / Trace(ray_), norm_f0_, SolverStatus::kPrimalInfeasible,
                             "dual ray found (projected): Y >= 0, tr(F_i Y) ~ 0, tr(F_0 Y) = 1",
                             "projected dual ray, 1 / tr(Y)");
    ray_found_ = end.status == SolverStatus::kPrimalInfeasible;
    return end;
  }
  if (pobj < 0.0) {
    for (int b = 0; b < nb_; ++b) T1_.blocks[b] = F0_.blocks[b] + P_.blocks[b];
    if (Norm(T1_) / (-pobj) <= options_.infeasibility_certificate_tolerance) {
      return Decide(-pobj / x_.norm(), norm_c_, SolverStatus::kDualInfeasible,
                    "primal ray found: sum F_i x_i >= 0 (to the residual), c'x = -1",
                    "primal ray, 1 / ||x||_2");
    }
  }
  return std::nullopt;
}

Termination InteriorPoint::Decide(double margin, double scale, SolverStatus verdict,
                                  const char* found, const char* what) {
  progress_.certificate_margin = margin;
  if (MeaningfulMargin(margin, scale, options_.certificate_margin_tolerance)) {
    return Termination{verdict, found};
  }
  progress_.rounding_level = true;
  return Termination{SolverStatus::kInsufficientProgress, RoundingLevelMessage(what, margin, scale)};
}

// Candidate dual ray from the current Y (tr(F_0 Y) = dobj > 0): Yr = Yh - sum_i F_i z_i
// with Yh = Y / dobj and G z = A*(Yh) (G_ij = tr(F_i F_j)), so A*(Yr) = 0 up to rounding;
// then Yr /= tr(F_0 Yr). True (ray_ holds Yr, residual = ||A*(Yr)||_2) when tr(F_0 Yr) > 0,
// Yr is positive definite (Cholesky per block) and the residual is below the certificate
// tolerance.
bool InteriorPoint::ProjectedRay(double dobj, double* residual) {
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

void InteriorPoint::StoreCertificate(SolverStatus status, SolverSummary* summary,
                                     Solution* solution) {
  const double pobj = measures_.primal_objective, dobj = measures_.dual_objective;
  if (solution != nullptr) {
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
    summary->certificate_residual = ray_found_ ? ray_residual_ : aty_.head(k_).norm() / dobj;
  } else if (status == SolverStatus::kDualInfeasible) {
    // max(0, -lambda_min(sum F_i xhat_i)) with xhat = x / (-c'x).
    ApplyA(x_, &AX_);
    for (MatrixXd& blk : AX_.blocks) blk /= -pobj;
    summary->certificate_residual = std::max(0.0, -LambdaMin(AX_));
  }
}

double InteriorPoint::RayResidual(const BlockMatrix& y, double scale) {
  ApplyAdjoint(y, &e_);
  return e_.head(k_).norm() / scale;
}

// Near-degenerate certificates are often of low rank (the only rays are singular), so
// neither a projection onto {tr(F_i Y) = 0} (which leaves the cone) nor alternating
// projections (sublinear at a singular intersection) reach the tolerance. Instead
// Gauss-Newton on a factor W of y for the k_ + 1 equations
//   tr(W' F_i W) = 0 (i = 1..k_),  tr(W' F_0 W) = 1,
// least-squares steps J dW = -g with J's rows 2 vec(F_i W) (a complete orthogonal
// decomposition, so a rank-deficient J is fine), each step followed by AcceptCleanedRay.
bool InteriorPoint::CleanDualRay(const BlockMatrix& y, BlockMatrix* ray, double* residual) {
  std::vector<MatrixXd> w(nb_);
  std::vector<std::vector<int>> kept(nb_);  // diagonal blocks: kept entries
  long unknowns = 0;
  if (!FactorRay(y, &w, &kept, &unknowns)) return false;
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
    const Candidate candidate = AcceptCleanedRay(w, ray, residual);
    if (candidate == Candidate::kAccepted) return true;
    if (candidate == Candidate::kAbort) return false;
  }
  return false;
}

// y / tr(F_0 y) = W W' restricted to the eigenpairs above kCleanupRank * lambda_max(y)
// (per block; diagonal blocks y = w o w, kept: the entries kept). False when tr(F_0 y) <= 0
// or y has no positive eigenvalue.
bool InteriorPoint::FactorRay(const BlockMatrix& y, std::vector<MatrixXd>* w,
                              std::vector<std::vector<int>>* kept, long* unknowns) {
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
  for (int b = 0; b < nb_; ++b) {
    const int n = static_cast<int>(lambda[b].size());
    if (diagonal_[b]) {
      for (int k = 0; k < n; ++k) {
        if (lambda[b][k] > kCleanupRank * lmax) (*kept)[b].push_back(k);
      }
      (*w)[b] = VectorXd::Zero(n);
      for (int k : (*kept)[b]) (*w)[b](k, 0) = std::sqrt(lambda[b][k]);
      *unknowns += static_cast<long>((*kept)[b].size());
    } else {
      int r = 0;
      while (r < n && lambda[b][n - 1 - r] > kCleanupRank * lmax) ++r;
      (*w)[b] = vectors[b].rightCols(r) * lambda[b].tail(r).cwiseSqrt().asDiagonal();
      *unknowns += static_cast<long>(n) * r;
    }
  }
  return true;
}

// The candidate Y = W W' + s I, s the smallest of 0, 1e-16 ||W W'||_F 4^j (j < 12) with a
// Cholesky factor per block, normalised to tr(F_0 Y) = 1, is accepted when
// ||(tr(F_i Y))_i||_2 <= the certificate tolerance.
InteriorPoint::Candidate InteriorPoint::AcceptCleanedRay(const std::vector<MatrixXd>& w,
                                                         BlockMatrix* ray, double* residual) {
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
    if (!(t > 0.0)) return Candidate::kAbort;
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
        return Candidate::kAccepted;
      }
      return Candidate::kRejected;  // a larger shift only adds to the residual
    }
    shift = shift == 0.0 ? 1e-16 * norm : 4.0 * shift;
  }
  return Candidate::kRejected;
}

void AppendRun(const SolverSummary& run, SolverSummary* summary) {
  summary->iterations += run.iterations;
  summary->schur_seconds += run.schur_seconds;
  summary->factorization_seconds += run.factorization_seconds;
  summary->step_seconds += run.step_seconds;
  summary->total_seconds += run.total_seconds;
  summary->factorization_retries += run.factorization_retries;
  const int offset = static_cast<int>(summary->log.size());
  for (IterationLog row : run.log) {
    row.iteration += offset;
    summary->log.push_back(row);
  }
}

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

/// Adds phase 1's iterations, times and log rows to the main run's summary.
void AppendPhaseOne(const SolverSummary& s1, SolverSummary* summary) {
  summary->phase_one_ran = true;
  summary->phase_one_status = s1.status;
  summary->phase_one_iterations = s1.iterations;
  AppendRun(s1, summary);
}

/// Either a phase-1 iterate already passed a ray test on the original constraints
/// (y is that ray, tr(F_0 y) = 1, ray), or the optimum Y* with t* = tr(F_0 Y*) > 0 gives
/// Y* / t*. The residual is recomputed from the original problem's data.
void PhaseOneCertificate(InteriorPoint& ipm, const SolverOptions& options, bool ray, double t,
                         const BlockMatrix& y, SolverSummary* summary, Solution* solution) {
  const double r = ipm.RayResidual(y, t);  // of Yhat = Y / t
  // The phase-1 dual residual is relative to (1 + ||c||) = 2, so dividing by a small t*
  // can leave Y* / t* just above the certificate tolerance: clean it up, but only when t*
  // is above rounding. A certificate with tr(F_0 Y) = 1 proves
  // lambda_min(sum F_i x_i - F_0) <= -1 / tr(Y) for every x, and tr(Y* / t*) = 1 / t*:
  // with t* ~ 1e-16 ||F_0|| that margin is the data's rounding, and on weakly feasible
  // problems the cleanup would turn such a phase-1 optimum into a "certificate".
  const double tol = options.infeasibility_certificate_tolerance;
  const double norm_f0 = ipm.norm_f0();
  BlockMatrix cleaned;
  double rc = 0.0;
  const bool clean = !ray && r > tol && t > options.certificate_margin_tolerance * (1.0 + norm_f0) &&
                     ipm.CleanDualRay(y, &cleaned, &rc) && (rc = ipm.RayResidual(cleaned, 1.0)) <= tol;
  // The margin 1 / tr(Yhat) (MeaningfulMargin), as for the main run's certificates.
  const double margin = 1.0 / (clean ? Trace(cleaned) : Trace(y) / t);
  const bool passes = r <= tol || clean;
  if (!passes) {
    summary->message += fmt::format(
        "; phase 1 gave t = {:.3g} > 0 but the ray residual {:.2e} exceeds the certificate "
        "tolerance", t, r);
    return;
  }
  summary->certificate_margin = margin;
  if (!MeaningfulMargin(margin, norm_f0, options.certificate_margin_tolerance)) {
    summary->status = SolverStatus::kInsufficientProgress;
    summary->message += "; phase 1: " + RoundingLevelMessage("dual ray, 1 / tr(Y)", margin, norm_f0);
    return;
  }
  summary->status = SolverStatus::kPrimalInfeasible;
  summary->message =
      ray ? "phase 1: dual ray Y >= 0, tr(F_i Y) ~ 0, tr(F_0 Y) = 1 (ratio test)"
          : fmt::format("phase 1: min t = {:.6g} > 0; dual ray Y >= 0, tr(F_i Y) ~ 0, "
                        "tr(F_0 Y) = 1{}", t,
                        clean ? fmt::format(" (cleaned up from residual {:.2e})", r) : std::string());
  summary->certificate_residual = clean ? rc : r;
  if (solution != nullptr) {
    if (clean) {
      solution->Y = cleaned;
    } else {
      solution->Y = y;
      for (Eigen::MatrixXd& blk : solution->Y.blocks) blk /= t;
    }
  }
}

}  // namespace

// The ratio tests can stall short of their tolerance on a primal infeasible problem (the
// iterates grow too slowly). When the method stopped without a verdict while the primal
// residual stayed large, solve the phase-1 problem.
void RunPhaseOne(const Problem& problem, const SolverOptions& options, SolverSummary* summary,
                 Solution* solution) {
  const bool undecided = summary->status == SolverStatus::kInsufficientProgress ||
                         summary->status == SolverStatus::kMaxIterations ||
                         summary->status == SolverStatus::kNumericalError;
  if (!undecided || !(summary->primal_infeasibility > options.reduced_infeasibility_tolerance) ||
      summary->iterations >= options.max_iterations) {
    return;
  }
  const Problem aux = PhaseOneProblem(problem);
  SolverOptions aux_options = options;
  aux_options.max_iterations = options.max_iterations - summary->iterations;
  Solution aux_solution;
  if (options.verbosity > 0) fmt::print(stderr, "phase 1: min t s.t. sum F_i x_i + t I - F_0 >= 0\n");
  InteriorPoint ipm(aux, aux_options, problem.num_variables());
  const SolverSummary s1 = ipm.Run(&aux_solution);
  AppendPhaseOne(s1, summary);
  const bool ray = s1.status == SolverStatus::kPrimalInfeasible;
  const double t = ray ? 1.0 : s1.dual_objective;
  if (ray || (IsSolutionUsable(s1.status) && t > 0.0 && s1.primal_objective > 0.0)) {
    PhaseOneCertificate(ipm, options, ray, t, aux_solution.Y, summary, solution);
    return;
  }
  summary->message += fmt::format("; phase 1 ended {} with t = {:.3g}", ToString(s1.status),
                                  s1.primal_objective);
  if (s1.certificate_margin > 0.0) {
    summary->certificate_margin = s1.certificate_margin;
    summary->message += " (" + s1.message + ")";
  }
}

}  // namespace rampart::sdp::internal
