// The interior-point loop (docs/sdp-solver.md, "Method" and "Stages and files"):
// infeasible-start primal-dual path following with Mehrotra's predictor-corrector, HKM
// (default) or NT direction, CSDP's starting point. The stages are in residuals.cc,
// termination.cc, step.cc, infeasibility.cc and reporting.cc; the Schur complement in
// schur.cc.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "gram.h"
#include "interior_point.h"
#include "reporting.h"

namespace rampart::sdp::internal {

using Eigen::MatrixXd;
using Eigen::VectorXd;

InteriorPoint::InteriorPoint(const Problem& problem, const SolverOptions& options,
                             int ray_constraints)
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
  AllocateWorkspace();
  AddMatrix(0, 1.0, &F0_);
  norm_f0_ = Norm(F0_);
  norm_c_ = problem.c.norm();
  max_abs_f0_ = 0.0;
  for (const MatrixXd& blk : F0_.blocks) max_abs_f0_ = std::max(max_abs_f0_, blk.cwiseAbs().maxCoeff());
  max_abs_c_ = m_ > 0 ? problem.c.cwiseAbs().maxCoeff() : 0.0;
  FactorGramMatrix();
}

void InteriorPoint::AllocateWorkspace() {
  auto alloc = [&](BlockMatrix* b) {
    b->blocks.clear();
    for (const BlockStructure& s : problem_.blocks) {
      b->blocks.push_back(MatrixXd::Zero(s.size, s.type == BlockType::kDiagonal ? 1 : s.size));
    }
  };
  for (BlockMatrix* b : {&F0_, &X_, &Y_, &Xinv_, &P_, &dX_, &dY_, &dXa_, &dYa_, &R_, &T1_, &T2_,
                         &AX_, &D_, &Ginv_, &SP_, &dY_restore_, &ray_, &best_X_, &best_Y_,
                         &cg_sv_, &cg_dX_, &cg_dY_}) {
    alloc(b);
  }
  // Reserved first: a reallocation would copy the preallocated LLT / eigensolvers, whose
  // size constructors leave `m_info` uninitialised (a read UBSan reports).
  for (auto* v : {&llt_x_, &llt_y_, &check_llt_}) v->reserve(nb_);
  eig_.reserve(nb_);
  lanczos_eig_.reserve(nb_);
  for (const BlockStructure& s : problem_.blocks) {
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
  for (VectorXd* v : {&x_, &dx_, &dxa_, &rhs_, &aty_, &d_, &e_, &best_x_, &cg_r_, &cg_z_, &cg_p_,
                      &cg_q_, &cg_dx_}) {
    *v = VectorXd::Zero(m_);
  }
}

// G_ij = tr(F_i F_j) for the dual restoration and, over the leading k_ constraints, the
// projected ray (m <= options.dense_gram_max_order). Above that order G is formed sparse and factored
// supernodally (the restoration only): without it the dual residual of large problems
// (the chordal conversions of corridor LMIs) keeps the error of every direction.
void InteriorPoint::FactorGramMatrix() {
  ray_z_ = VectorXd::Zero(k_);
  if (m_ > options_.dense_gram_max_order) {
    std::vector<int> column_start, row_index;
    std::vector<double> values;
    if (!SparseGramMatrix(problem_, kGramMaxProducts, &column_start, &row_index, &values)) return;
    try {
      sparse_gram_ = std::make_unique<SupernodalCholesky>(m_, column_start, row_index);
    } catch (const std::runtime_error&) {
      return;  // CHOLMOD's analysis failed: no restoration, as before
    }
    have_gram_ = sparse_gram_->factor_flops() <= kGramMaxFlops && sparse_gram_->Factor(values);
    if (!have_gram_) sparse_gram_.reset();
    return;
  }
  if (m_ <= 0) return;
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
}

void InteriorPoint::SolveGram(VectorXd* v) {
  if (sparse_gram_) {
    sparse_gram_->Solve(v->data());
  } else {
    gram_.solveInPlace(*v);
  }
}

// CSDP's starting point: x = 0, Y = 10 alpha I, X = 10 beta I with
// alpha = n max_i (1 + |c_i|) / (1 + ||F_i||_F), beta = (1 + max(max_i ||F_i||, ||F_0||)) /
// sqrt(n), times start_scale_ (1 except in the retry from a larger start).
bool InteriorPoint::SetStartingPoint() {
  const double n = static_cast<double>(total_dimension_);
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
  const double beta0 = start_scale_.primal * (1.0 + max_norm) / std::sqrt(n);
  if (alpha0 == 0.0) alpha0 = 1.0;
  alpha0 *= start_scale_.dual;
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
  start_norm_ = Growth{Norm(X_), Norm(Y_)};
  largest_norm_ = start_norm_;
  return TryFactor(X_, 0.0, X_, &llt_x_) && TryFactor(Y_, 0.0, Y_, &llt_y_);
}

SolverSummary InteriorPoint::Run(Solution* solution) {
  const Clock::time_point start = Clock::now();
  SolverSummary summary;
  summary.direction = options_.direction;
  summary.schur_factorization_used = schur_.used();
  summary.schur_density = schur_.density();
  summary.num_variables = m_;
  summary.total_dimension = total_dimension_;
  if (!SetStartingPoint()) {
    summary.status = SolverStatus::kNumericalError;
    summary.message = "the starting point is not positive definite";
    return summary;
  }
  if (options_.verbosity > 0) fmt::print(stderr, "{}\n", LogHeader());

  Step step;  // the last step's lengths and centring, logged with the next iterate
  std::optional<Termination> end;
  for (int iteration = 0;; ++iteration) {
    // Residuals of the current iterate, the best iterate so far, the log row.
    UpdateResiduals(/*restore_dual=*/true);
    RecordBestIterate();
    largest_norm_.primal = std::max(largest_norm_.primal, Norm(X_));
    largest_norm_.dual = std::max(largest_norm_.dual, Norm(Y_));
    LogIteration(iteration, step, start, &summary);
    summary.iterations = iteration;
    // Stopping tests: Solved, a certificate, limits, no progress.
    end = CheckTermination(iteration, start);
    if (end) break;

    // Schur complement M_ij = tr(F_i A F_j B) for the direction's scaling, factored.
    const Clock::time_point t0 = Clock::now();
    ComputeScaling();
    if (options_.direction == SearchDirection::kHkm) {
      schur_.Form(Xinv_, Y_);
    } else {
      schur_.Form(D_, D_);
    }
    const Clock::time_point t1 = Clock::now();
    summary.schur_seconds += Seconds(t0, t1);
    const bool factored = schur_.Factor(&summary.factorization_retries);
    const Clock::time_point t2 = Clock::now();
    summary.factorization_seconds += Seconds(t1, t2);
    if (!factored) {
      end = Termination{SolverStatus::kNumericalError,
                        "the Schur complement could not be factored, even regularised"};
      break;
    }

    // Predictor, final affine step or centred corrector, step lengths, update.
    end = TakeStep(iteration, &step);
    summary.step_seconds += Seconds(t2, Clock::now());
    if (end) break;
  }
  Finish(*end, start, &summary, solution);
  return summary;
}

void InteriorPoint::LogIteration(int iteration, const Step& step, Clock::time_point start,
                                 SolverSummary* summary) const {
  const Measures& r = measures_;
  IterationLog row;
  row.iteration = iteration;
  row.primal_objective = r.primal_objective;
  row.dual_objective = r.dual_objective;
  row.relative_gap = r.relative_gap;
  row.primal_infeasibility = r.primal_infeasibility;
  row.dual_infeasibility = r.dual_infeasibility;
  row.mu = r.mu;
  row.primal_step = step.primal;
  row.dual_step = step.dual;
  row.sigma = step.sigma;
  row.seconds = Seconds(start, Clock::now());
  summary->log.push_back(row);
  if (options_.verbosity > 0) fmt::print(stderr, "{}\n", FormatLogRow(row));
}

std::optional<Termination> InteriorPoint::TakeStep(int iteration, Step* step) {
  // Predictor (sigma = 0); its direction is kept as (dxa, dXa, dYa).
  PredictorDirection();
  for (int b = 0; b < nb_; ++b) {
    dXa_.blocks[b] = dX_.blocks[b];
    dYa_.blocks[b] = dY_.blocks[b];
  }
  dxa_ = dx_;
  const double max_primal = MaxStep(X_, llt_x_, dXa_);
  const double max_dual = MaxStep(Y_, llt_y_, dYa_);
  if (progress_.best_scaled < 1e4 && TryFinalAffineStep(max_primal, max_dual, step)) {
    return std::nullopt;
  }
  // Corrector towards sigma mu, with Mehrotra's second-order term.
  const double sigma = Centring(max_primal, max_dual, *step);
  CorrectorDirection(sigma * measures_.mu);
  if (!dx_.allFinite()) {
    return Termination{SolverStatus::kNumericalError, "the search direction is not finite"};
  }
  if (!StepLengths(iteration, step)) {
    return Termination{SolverStatus::kNumericalError,
                       "no positive definite step along the search direction"};
  }
  step->sigma = sigma;
  x_ += step->primal * dx_;
  for (int b = 0; b < nb_; ++b) {
    X_.blocks[b] += step->primal * dX_.blocks[b];
    Y_.blocks[b] += step->dual * dY_.blocks[b];
  }
  return std::nullopt;
}

// The outcome: the final status (best iterate, AlmostSolved), the measures, the DIMACS
// errors, the solution and, for a verdict of infeasibility, its certificate.
void InteriorPoint::Finish(Termination end, Clock::time_point start, SolverSummary* summary,
                           Solution* solution) {
  FinalStatus(&end);
  const Measures& r = measures_;
  summary->primal_objective = r.primal_objective;
  summary->dual_objective = r.dual_objective;
  summary->relative_gap = r.relative_gap;
  summary->primal_infeasibility = r.primal_infeasibility;
  summary->dual_infeasibility = r.dual_infeasibility;
  summary->status = end.status;
  summary->message = end.message;
  summary->certificate_margin = progress_.certificate_margin;
  DimacsErrors(summary->dimacs_errors);
  if (solution != nullptr) {
    solution->x = x_;
    solution->X = X_;
    solution->Y = Y_;
  }
  StoreCertificate(end.status, summary, solution);
  summary->total_seconds = Seconds(start, Clock::now());
}

}  // namespace rampart::sdp::internal
