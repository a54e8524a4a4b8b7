// Internal: the interior-point iteration of rampart's SDP solver, split in stages as
// Clarabel splits its solver (docs/sdp-solver.md, "Stages and files"). Not a public header.
//
//   interior_point.cc  workspace allocation, starting point, the Run loop, the outcome
//   residuals.cc       A(x), A*(Y), primal and dual residuals, dual restoration, DIMACS errors
//   termination.cc     the best iterate, the stopping tests (an optional status), AlmostSolved
//   step.cc            scaling, predictor and corrector directions, step lengths, centring
//   infeasibility.cc   the ray tests, the projected ray, ray clean-up, phase 1
//   reporting.cc       names, log rows, BriefReport, FullReport, ToJson
//
// The primal is  min c'x  s.t.  X = sum_i F_i x_i - F_0 >= 0, the dual  max tr(F_0 Y)  s.t.
// tr(F_i Y) = c_i, Y >= 0. Every workspace is allocated in the constructor; the stages
// only write into it.
#pragma once

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/solver.h"
#include "schur.h"
#include "supernodal.h"

namespace rampart::sdp::internal {

using Clock = std::chrono::steady_clock;
inline double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// tr(A B) of symmetric block matrices (diagonal blocks stored as n x 1 columns).
inline double Inner(const BlockMatrix& a, const BlockMatrix& b) {
  double s = 0.0;
  for (size_t k = 0; k < a.blocks.size(); ++k) s += a.blocks[k].cwiseProduct(b.blocks[k]).sum();
  return s;
}
/// tr of a block matrix.
inline double Trace(const BlockMatrix& a) {
  double s = 0.0;
  for (const Eigen::MatrixXd& blk : a.blocks) s += blk.cols() == 1 ? blk.sum() : blk.trace();
  return s;
}
/// Frobenius norm of a block matrix (diagonal blocks: of their diagonal).
inline double Norm(const BlockMatrix& a) {
  double s = 0.0;
  for (const Eigen::MatrixXd& blk : a.blocks) s += blk.squaredNorm();
  return std::sqrt(s);
}
/// Whether a certificate's proven margin is a verdict: margin > tol (1 + scale), with
/// scale ||F_0||_F for a dual ray, ||c||_2 for a primal ray (docs/sdp-solver.md,
/// "Certificate margin").
inline bool MeaningfulMargin(double margin, double scale, double tol) {
  return std::isfinite(margin) && margin > tol * (1.0 + scale);
}
/// The message of a certificate refused at rounding level.
std::string RoundingLevelMessage(const char* what, double margin, double scale);

/// How a run ended: a status with its message.
struct Termination {
  SolverStatus status = SolverStatus::kNotRun;
  std::string message;
};

/// The measures of the current iterate (residuals.cc; docs/sdp-solver.md, "Status tests").
struct Measures {
  double primal_objective = 0.0;  ///< c'x
  double dual_objective = 0.0;    ///< tr(F_0 Y)
  double mu = 0.0;                ///< tr(X Y) / n
  double relative_gap = 0.0;
  double primal_infeasibility = 0.0;  ///< ||P||_F / (1 + ||F_0||_F)
  double dual_infeasibility = 0.0;    ///< ||d||_2 / (1 + ||c||_2)
};

/// The last step: its lengths and its centring (the log's alphaP, alphaD, sigma).
struct Step {
  double primal = 0.0;
  double dual = 0.0;
  double sigma = 0.0;
};

/// What the stopping tests carry from one iteration to the next (termination.cc).
struct Progress {
  /// Best max(gap, pinf, dinf) at a halving and the iteration it was reached.
  double best_measure = kInfinity;
  int best_iteration = 0;
  /// mu at its last halving and max(pinf, dinf) then: a halving of mu without a rise of
  /// the infeasibilities is progress too (the relative gap, bounded by 1, hardly moves while
  /// c'x is far above tr(F_0 Y); docs/sdp-solver.md, "Status tests").
  double mu_mark = kInfinity;
  double mu_mark_infeasibility = kInfinity;
  /// Best max(gap/tol, pinf/tol, dinf/tol); its iterate is kept in best_x_, best_X_, best_Y_.
  double best_scaled = kInfinity;
  double best_dual_infeasibility = kInfinity;
  /// ||A*(Y)|| / tr(F_0 Y) at the previous iteration (a ray in progress).
  double previous_ray_ratio = kInfinity;
  /// End game: the scaled measure at the last halving and its iteration (-1: not begun).
  double stall_mark = kInfinity;
  int stall_iteration = -1;
  /// The last certificate's margin; rounding_level when it was refused.
  double certificate_margin = 0.0;
  bool rounding_level = false;
};

/// How far a run's iterates grew: the largest ||X||_F and ||Y||_F over its iterates, over
/// the starting point's.
struct Growth {
  double primal = 1.0;
  double dual = 1.0;
};

/// The retry from a larger start runs when an undecided HKM run's iterates grew by at least
/// this factor on one side (solver.cc; docs/sdp-solver.md, "Retry from a larger start").
inline constexpr double kRetryGrowth = 100.0;

/// The interior-point iteration. Every workspace is allocated in the constructor.
class InteriorPoint {
 public:
  /// ray_constraints: the dual-ray tests use the leading ray_constraints constraints only
  /// (-1: all). The phase-1 problem passes the original m, so a phase-1 iterate can
  /// certify the original problem's primal infeasibility.
  InteriorPoint(const Problem& problem, const SolverOptions& options, int ray_constraints = -1);

  /// Solves from CSDP's starting point; never throws on a numerical outcome.
  SolverSummary Run(Solution* solution);

  /// For the retry from a larger start: CSDP's starting X scaled by primal_scale and Y by
  /// dual_scale, and the conjugate-gradient refinement of the dual direction whenever the
  /// plain refinement leaves an error not small against d, on every iteration (not only in
  /// the end game): from such a start the scaled iterates span many orders of magnitude
  /// from the first iteration on. Call before Run.
  void UseLargerStart(double primal_scale, double dual_scale) {
    start_scale_ = Growth{primal_scale, dual_scale};
    refine_throughout_ = true;
  }
  /// The growth of the last Run's iterates.
  Growth growth() const {
    return Growth{largest_norm_.primal / start_norm_.primal, largest_norm_.dual / start_norm_.dual};
  }
  /// ||F_0||_F of this problem (the phase-1 problem keeps the original F_0).
  double norm_f0() const { return norm_f0_; }
  /// ||(tr(F_i Y))_i||_2 / scale over the leading ray_constraints constraints (for the
  /// phase-1 problem: the original problem's constraints).
  double RayResidual(const BlockMatrix& y, double scale);
  /// Clean-up of an approximate dual ray y (docs/sdp-solver.md, "Phase-1 ray cleanup"):
  /// y = W W' above kCleanupRank lambda_max, Gauss-Newton on W for tr(W' F_i W) = 0,
  /// tr(W' F_0 W) = 1; true with *ray (tr(F_0 ray) = 1) and *residual when a candidate
  /// W W' + s I meets the certificate tolerance. False when the Jacobian would exceed
  /// kCleanupMaxEntries entries.
  bool CleanDualRay(const BlockMatrix& y, BlockMatrix* ray, double* residual);

 private:
  // interior_point.cc
  void AllocateWorkspace();
  void FactorGramMatrix();
  /// v = G^-1 v with the dense or the sparse factor of the Gram matrix (have_gram_).
  void SolveGram(Eigen::VectorXd* v);
  bool SetStartingPoint();
  void LogIteration(int iteration, const Step& step, Clock::time_point start,
                    SolverSummary* summary) const;
  /// One predictor-corrector step from the factored Schur complement (step.cc's stages);
  /// a Termination when it failed.
  std::optional<Termination> TakeStep(int iteration, Step* step);
  void Finish(Termination end, Clock::time_point start, SolverSummary* summary,
              Solution* solution);

  // residuals.cc
  /// out += alpha F_k (k = 0..m).
  void AddMatrix(int k, double alpha, BlockMatrix* out) const;
  /// out = sum_i F_i v_i.
  void ApplyA(const Eigen::VectorXd& v, BlockMatrix* out) const;
  /// out_i = tr(F_i B), B symmetric.
  void ApplyAdjoint(const BlockMatrix& B, Eigen::VectorXd* out) const;
  /// P = A(x) - F_0 - X, d = c - A*(Y) (with the dual restoration when restore_dual),
  /// and measures_ from them.
  void UpdateResiduals(bool restore_dual);
  void RestoreDualFeasibility();
  double LambdaMin(const BlockMatrix& V);
  void DimacsErrors(double out[6]);

  // termination.cc
  /// max(gap/tol, pinf/tol, dinf/tol) of measures_.
  double ScaledMeasure() const;
  void RecordBestIterate();
  /// The stopping tests in their order; nullopt when the iteration goes on.
  std::optional<Termination> CheckTermination(int iteration, Clock::time_point start);
  std::optional<Termination> CheckProgress(int iteration);
  /// An undecided run returns the best iterate if the last is worse; AlmostSolved when
  /// the reduced tolerances hold.
  void FinalStatus(Termination* end);

  // step.cc
  /// Scaling matrices for the Schur complement: HKM (X^-1, Y); NT (D, D), D = W^-1.
  void ComputeScaling();
  void PredictorDirection();
  void CorrectorDirection(double sigma_mu);
  /// dx = M^-1 rhs_, dX = A(dx) + P, dY = R - S(dX), refined (both directions).
  void SolveForDirection();
  void RefineDual();
  /// out = S(V): sym(X^-1 V Y) (HKM), sym(D V D) (NT), V o D on diagonal blocks; exactly
  /// symmetric.
  void ApplyScaling(const BlockMatrix& V, BlockMatrix* out);
  /// Conjugate gradients on A*(S(A(dx))) = rhs for the direction's dual equations, when
  /// the plain refinement stagnates (docs/sdp-solver.md, "Method" 7); r = current residual
  /// A*(dY) - d. Returns the final ||d - A*(dY)||.
  double ConjugateGradientRefinement(double target);
  /// Takes the predictor point when it meets every tolerance (the final affine step).
  bool TryFinalAffineStep(double max_primal, double max_dual, Step* step);
  /// The corrector's sigma (CenteringRule) from the predictor's maximal steps.
  double Centring(double max_primal, double max_dual, const Step& previous) const;
  /// Corrector step lengths with the dual-residual and Cholesky safeguards; false when
  /// no positive definite step was found.
  bool StepLengths(int iteration, Step* step);
  /// After a cut by the dual-residual safeguard: the direction projected onto
  /// {A*(dY) = d} when it allows a longer dual step (alpha_d raised, dY replaced).
  void ProjectedDualStep(double* alpha_d);
  /// Largest alpha with V + alpha dV >= 0 (infinity if none), given the factors of V.
  double MaxStep(const BlockMatrix& V, const std::vector<Eigen::LLT<Eigen::MatrixXd>>& llt,
                 const BlockMatrix& dV);
  double LanczosLambdaMin(int b, const Eigen::LLT<Eigen::MatrixXd>& llt,
                          const Eigen::MatrixXd& dV);
  /// Cholesky of V + alpha dV into llt (V unchanged); false if not positive definite.
  bool TryFactor(const BlockMatrix& V, double alpha, const BlockMatrix& dV,
                 std::vector<Eigen::LLT<Eigen::MatrixXd>>* llt);

  // infeasibility.cc
  /// The ray tests on the current iterate (plain and projected dual ray, primal ray).
  std::optional<Termination> CheckCertificates();
  /// A certificate is a verdict only above rounding (MeaningfulMargin); else the run
  /// ends kInsufficientProgress. Records the margin in progress_.
  Termination Decide(double margin, double scale, SolverStatus verdict, const char* found,
                     const char* what);
  bool ProjectedRay(double dobj, double* residual);
  /// The certificate in *solution and summary->certificate_residual (infeasible runs).
  void StoreCertificate(SolverStatus status, SolverSummary* summary, Solution* solution);
  bool FactorRay(const BlockMatrix& y, std::vector<Eigen::MatrixXd>* w,
                 std::vector<std::vector<int>>* kept, long* unknowns);
  /// What became of a cleaned-up candidate: the certificate, try the next Gauss-Newton
  /// step, or give up (tr(F_0 Y) <= 0).
  enum class Candidate { kAccepted, kRejected, kAbort };
  Candidate AcceptCleanedRay(const std::vector<Eigen::MatrixXd>& w, BlockMatrix* ray,
                             double* residual);

  const Problem& problem_;
  const SolverOptions& options_;
  const int m_;
  const int nb_;
  int total_dimension_ = 0;
  std::vector<bool> diagonal_;
  SchurComplement schur_;
  BlockMatrix F0_, X_, Y_, Xinv_, P_, dX_, dY_, dXa_, dYa_, R_, T1_, T2_, AX_, D_, Ginv_, SP_;
  std::vector<Eigen::LLT<Eigen::MatrixXd>> llt_x_, llt_y_, check_llt_;
  std::vector<Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>> eig_;
  std::vector<Eigen::VectorXd> sigma_nt_;
  static constexpr int kLanczosMinOrder = 40;
  bool exact_steps_ = false;  ///< eigenvalue decompositions instead of Lanczos (end game)
  // UseLargerStart: the factors of X_0 (primal) and Y_0 (dual), the refinement on every
  // iteration. ||X_0||_F, ||Y_0||_F and the largest of the run (growth()).
  Growth start_scale_;
  bool refine_throughout_ = false;
  Growth start_norm_, largest_norm_;
  int dual_floor_cuts_ = 0;   ///< consecutive dual steps the safeguard held at its floor
  static constexpr int kFloorStall = 3;
  static constexpr int kLanczosSteps = 30;
  static constexpr int kStallIterations = 5;
  std::vector<Eigen::MatrixXd> lanczos_basis_;
  std::vector<Eigen::VectorXd> lanczos_w_, lanczos_t_, lanczos_c_, lanczos_diag_, lanczos_sub_;
  std::vector<Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>> lanczos_eig_;
  Eigen::VectorXd x_, dx_, dxa_, rhs_, aty_, d_, e_, best_x_;
  // Conjugate-gradient refinement (RefineDual): residual, preconditioned residual,
  // search direction, operator times it, the direction before the refinement.
  Eigen::VectorXd cg_r_, cg_z_, cg_p_, cg_q_, cg_dx_;
  BlockMatrix cg_sv_, cg_dX_, cg_dY_;
  static constexpr int kCgIterations = 30;
  static constexpr int kCgStagnation = 10;  ///< iterations without a new best residual
  /// Conjugate gradients run when the refined error exceeds this fraction of ||d||.
  static constexpr double kCgErrorFraction = 0.1;
  BlockMatrix best_X_, best_Y_;
  Measures measures_;
  Progress progress_;
  // Gram matrix G_ij = tr(F_i F_j) for the dual feasibility restoration: dense for
  // m <= options.dense_gram_max_order, else sparse (gram.h) within the two budgets below.
  bool have_gram_ = false;
  Eigen::LLT<Eigen::MatrixXd> gram_;
  std::unique_ptr<SupernodalCholesky> sparse_gram_;
  /// Entry products of forming the sparse G, and flops of factoring it (about those of a
  /// dense Cholesky of order 3000, done once per solve).
  static constexpr double kGramMaxProducts = 1e8;
  static constexpr double kGramMaxFlops = 1e10;
  BlockMatrix dY_restore_;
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
  Eigen::LLT<Eigen::MatrixXd> ray_gram_;
  bool have_ray_gram_ = false;
  Eigen::VectorXd ray_z_;
  /// Projected dual ray (ProjectedRay) and its residual; ray_found_ when it was accepted.
  BlockMatrix ray_;
  double ray_residual_ = 0.0;
  bool ray_found_ = false;
  double norm_f0_ = 0.0, norm_c_ = 0.0, max_abs_f0_ = 0.0, max_abs_c_ = 0.0;
};

/// Phase 1 after an undecided main run (infeasibility.cc; docs/sdp-solver.md,
/// "Infeasibility detection"): solves min t s.t. sum F_i x_i + t I - F_0 >= 0 when the run
/// ended undecided with a large primal residual, and turns a certificate of it into
/// kPrimalInfeasible. Updates *summary and *solution.
void RunPhaseOne(const Problem& problem, const SolverOptions& options, SolverSummary* summary,
                 Solution* solution);

/// Adds a further run's iterations, times, factorization retries and log rows (numbered
/// on from the summary's) to *summary (phase 1, the NT retry).
void AppendRun(const SolverSummary& run, SolverSummary* summary);

/// The retry from a larger start after an undecided HKM run (solver.cc; docs/sdp-solver.md,
/// "Retry from a larger start"): when the HKM run, and phase 1 if it ran, ended
/// kInsufficientProgress or kNumericalError and the HKM run's iterates grew by kRetryGrowth
/// or more, solves the problem again with HKM from the starting point scaled by that growth
/// (InteriorPoint::UseLargerStart) in the iterations left, and keeps that run when it
/// reaches a verdict. Updates *summary and *solution.
void RetryFromLargerStart(const Problem& problem, const SolverOptions& options,
                          const Growth& growth, SolverSummary* summary, Solution* solution);

/// The NT retry after an undecided HKM run (solver.cc; docs/sdp-solver.md, "Retry with
/// the NT direction"): when the HKM run, and phase 1 if it ran, ended kInsufficientProgress
/// or kNumericalError, solves the problem again from the start with the NT direction in
/// the iterations left, and keeps that run when it reaches a verdict (Solved, AlmostSolved
/// or a checked infeasibility certificate). Updates *summary and *solution.
void RetryWithNt(const Problem& problem, const SolverOptions& options, SolverSummary* summary,
                 Solution* solution);

}  // namespace rampart::sdp::internal
