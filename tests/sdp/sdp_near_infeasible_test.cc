// Verdicts of the SDP solver on primal infeasible problems whose infeasibility is known
// (docs/sdp-solver.md, "Solved on a nearly infeasible problem"). Each problem has a PSD
// Yr with tr(F_i Yr) = 0 (i = 1..m) and tr(F_0 Yr) = eps > 0, so for every x
//   tr((sum_i F_i x_i - F_0) Yr) = -eps,
// and with the solver's X >= 0 and P = sum_i F_i x_i - F_0 - X:
//   tr(P Yr) <= -eps  =>  ||P||_F >= eps / ||Yr||_F,
// i.e. the reported relative primal infeasibility pinf = ||P||_F / (1 + ||F_0||_F) is at
// least eps / (||Yr||_F (1 + ||F_0||_F)). A Solved or AlmostSolved verdict is correct
// ("feasible within the tolerance") only when that bound is below the tolerance met, and
// its pinf must not be below the bound. Every other verdict carries a certificate that is
// checked here from the data.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <boost/test/unit_test.hpp>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/solver.h"

namespace sdp = rampart::sdp;
using Eigen::MatrixXd;

namespace {

/// Dense F_k of a one-block symmetric problem of order n.
MatrixXd Dense(const sdp::Problem& p, int k, int n) {
  MatrixXd f = MatrixXd::Zero(n, n);
  for (const sdp::Entry& e : p.constraint_matrices[k]) {
    f(e.row, e.col) += e.value;
    if (e.row != e.col) f(e.col, e.row) += e.value;
  }
  return f;
}

double LambdaMin(const MatrixXd& a) {
  return Eigen::SelfAdjointEigenSolver<MatrixXd>(a, Eigen::EigenvaluesOnly).eigenvalues()(0);
}

/// Outcome of checking one verdict against the known certificate Yr.
struct Check {
  bool ok = true;
  std::string why;
};

/// Checks the verdict `s` with solution `sol` for the one-block problem p (order n)
/// whose infeasibility is certified by yr. Tolerances are the default options'.
Check CheckVerdict(const sdp::Problem& p, int n, const MatrixXd& yr,
                   const sdp::SolverSummary& s, const sdp::Solution& sol) {
  const sdp::SolverOptions o;
  const int m = p.num_variables();
  Check out;
  auto fail = [&out](const std::string& w) {
    out.ok = false;
    out.why += w + "; ";
  };
  const MatrixXd f0 = Dense(p, 0, n);
  double max_fi = f0.norm();
  for (int i = 1; i <= m; ++i) max_fi = std::max(max_fi, Dense(p, i, n).norm());
  if (sdp::IsSolutionUsable(s.status)) {
    const double tol = s.status == sdp::SolverStatus::kSolved
                           ? o.primal_infeasibility_tolerance
                           : o.reduced_infeasibility_tolerance;
    // tr(A(x) Yr) is not exactly 0 in floating point: |sum_i x_i tr(F_i Yr)| <= orth.
    double orth = 0.0;
    MatrixXd ax = -f0;
    for (int i = 1; i <= m; ++i) {
      const MatrixXd fi = Dense(p, i, n);
      orth += std::abs(sol.x[i - 1] * fi.cwiseProduct(yr).sum());
      ax += sol.x[i - 1] * fi;
    }
    const double bound =
        (f0.cwiseProduct(yr).sum() - orth) / (yr.norm() * (1.0 + f0.norm()));
    const MatrixXd& x = sol.X.blocks[0];
    if (Eigen::LLT<MatrixXd>(x).info() != Eigen::Success) fail("returned X is not PD");
    const double pinf = (ax - x).norm() / (1.0 + f0.norm());
    if (std::abs(pinf - s.primal_infeasibility) > 1e-6 * pinf + 1e-15) {
      fail("reported pinf differs from the recomputed one");
    }
    if (pinf > tol) fail("recomputed pinf above the tolerance met");
    // Rounding in P is ~1e-16 (||A(x)|| + ||F_0||); allow 1e-6 relative.
    if (s.primal_infeasibility < (1.0 - 1e-6) * bound) fail("pinf below the certificate's bound");
    if (bound > tol) fail("Solved/AlmostSolved although infeasible beyond the tolerance");
  } else if (s.status == sdp::SolverStatus::kPrimalInfeasible) {
    const MatrixXd& y = sol.Y.blocks[0];
    // Evaluating tr(F_i Y) in double costs ~n^2 u ||F_i|| ||Y||: allow 1e-14 ||F|| ||Y||.
    const double round = 1e-14 * max_fi * y.norm();
    if (LambdaMin(y) < -1e-12 * y.norm()) fail("certificate Y is not PSD");
    if (std::abs(f0.cwiseProduct(y).sum() - 1.0) > 1e-6 + round) fail("tr(F_0 Y) != 1");
    double r2 = 0.0;
    for (int i = 1; i <= m; ++i) r2 += std::pow(Dense(p, i, n).cwiseProduct(y).sum(), 2);
    if (std::sqrt(r2) > o.infeasibility_certificate_tolerance + round) {
      fail("certificate residual above the tolerance");
    }
  } else if (s.status == sdp::SolverStatus::kDualInfeasible) {
    // x / (-c'x) with sum F_i x_i >= -tol (DualInfeasible certificate).
    MatrixXd ax = MatrixXd::Zero(n, n);
    for (int i = 1; i <= m; ++i) ax += sol.x[i - 1] * Dense(p, i, n);
    if (std::abs(p.c.dot(sol.x) + 1.0) > 1e-10) fail("c'x != -1");
    if (LambdaMin(ax) < -(1.0 + 1e-6) * o.infeasibility_certificate_tolerance) {
      fail("primal ray not PSD to the tolerance");
    }
  }
  return out;
}

/// What the random infeasible scan found: verdicts by status, wrong verdicts
/// (CheckVerdict), the smallest relative margin of a PrimalInfeasible verdict.
struct InfeasibleScan {
  int counts[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  int wrong = 0;
  double min_margin = 1e300;
};

/// 20,000 random one-block problems (order 2-4, 1-3 variables), primal infeasible by
/// construction: Yr = V V' (V n x r, r = 1..n, standard normal), F_i = sym. matrices with
/// entries in Z/2 projected onto Yr's orthogonal complement, F_0 likewise plus
/// (eps / ||Yr||^2) Yr with eps = 10^-k, k = 0..6; c_i = round(2 N(0,1)). std::mt19937,
/// seed 12345, libstdc++'s normal_distribution. Every verdict is checked (CheckVerdict).
InfeasibleScan ScanRandomInfeasible(const sdp::SolverOptions& options) {
  std::mt19937 gen(12345);
  std::normal_distribution<double> normal(0.0, 1.0);
  InfeasibleScan scan;
  for (int t = 0; t < 20000; ++t) {
    const int n = 2 + static_cast<int>(gen() % 3);
    const int m = 1 + static_cast<int>(gen() % 3);
    const int r = 1 + static_cast<int>(gen() % n);
    const MatrixXd v = MatrixXd::NullaryExpr(n, r, [&] { return normal(gen); });
    const MatrixXd yr = v * v.transpose();
    auto random_symmetric = [&] {
      const MatrixXd a =
          MatrixXd::NullaryExpr(n, n, [&] { return std::round(4 * normal(gen)) / 2; });
      return MatrixXd(a + a.transpose());
    };
    std::vector<MatrixXd> f(m + 1);
    for (int i = 0; i <= m; ++i) f[i] = random_symmetric();
    for (int i = 1; i <= m; ++i) {
      f[i] -= (f[i].cwiseProduct(yr).sum() / yr.squaredNorm()) * yr;
    }
    const double eps = std::pow(10.0, -static_cast<double>(gen() % 7));
    f[0] -= (f[0].cwiseProduct(yr).sum() / yr.squaredNorm() - eps / yr.squaredNorm()) * yr;
    sdp::Problem p;
    p.blocks = {{sdp::BlockType::kSymmetric, n}};
    p.c.resize(m);
    for (int i = 0; i < m; ++i) p.c[i] = std::round(2 * normal(gen));
    p.constraint_matrices.assign(m + 1, {});
    for (int i = 0; i <= m; ++i) {
      for (int a = 0; a < n; ++a) {
        for (int b = a; b < n; ++b) {
          if (f[i](a, b) != 0.0) p.constraint_matrices[i].push_back({0, a, b, f[i](a, b)});
        }
      }
    }
    sdp::Solution sol;
    const sdp::SolverSummary s = sdp::Solve(p, options, &sol);
    ++scan.counts[static_cast<int>(s.status)];
    if (s.status == sdp::SolverStatus::kPrimalInfeasible) {
      scan.min_margin =
          std::min(scan.min_margin, s.certificate_margin / (1.0 + Dense(p, 0, n).norm()));
    }
    const Check c = CheckVerdict(p, n, yr, s, sol);
    if (!c.ok) {
      ++scan.wrong;
      BOOST_TEST_MESSAGE("problem " << t << " (n " << n << ", m " << m << ", eps " << eps
                                    << "): " << sdp::ToString(s.status) << ": " << c.why);
    }
  }
  std::string tally;
  for (int k = 0; k < 9; ++k) {
    if (scan.counts[k] > 0) {
      tally += sdp::ToString(static_cast<sdp::SolverStatus>(k)) + " " +
               std::to_string(scan.counts[k]) + ", ";
    }
  }
  BOOST_TEST_MESSAGE("verdicts: " << tally << "smallest relative certificate margin "
                                   << scan.min_margin);
  return scan;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(sdp_near_infeasible_test)

// The one Solved verdict of the scan below (problem 17164, eps = 1e-6), data printed
// with 17 digits. Yr is positive definite (rank 2), so tr((A(x) - F_0) Yr) = -1e-6 < 0
// forbids A(x) - F_0 >= 0 for every x: the problem is infeasible. But only by
// lambda_min(A(x) - F_0) <= -1e-6 / tr(Yr) = -5.1e-8, and the certificate's bound on the
// relative primal infeasibility is 1e-6 / (||Yr||_F (1 + ||F_0||_F)) = 3.95e-9 < 1e-8:
// Solved is the correct "feasible within the tolerance" verdict. Observed when this test
// was added: Solved in 6 iterations, pinf = 9.39e-9, lambda_min(A(x) - F_0) = -8.2e-8,
// c'x = -8.2932359 (the dual is unbounded in exact arithmetic, by 1e-6 t along t Yr).
BOOST_AUTO_TEST_CASE(solved_within_tolerance_of_infeasible) {
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kSymmetric, 2}};
  p.c = Eigen::Vector2d(2.0, 2.0);
  p.constraint_matrices = {
      {{0, 0, 0, 5.7893517151626357}, {0, 0, 1, -2.9252467194883982},
       {0, 1, 1, -9.7917239458549776}},
      {{0, 0, 0, 2.0849193676179998}, {0, 0, 1, 2.2124173130160267},
       {0, 1, 1, 2.1683178118225239}},
      {{0, 0, 0, -4.3832391921380438}, {0, 0, 1, -0.58765513163738747},
       {0, 1, 1, 2.5270365664631762}},
  };
  MatrixXd yr(2, 2);
  yr << 8.7905277955961552, -9.4581376359006342, -9.4581376359006342, 10.848572625391792;
  // The premise: tr(F_i Yr) = 0 to rounding, tr(F_0 Yr) = 1e-6, Yr > 0.
  BOOST_TEST(std::abs(Dense(p, 1, 2).cwiseProduct(yr).sum()) <= 1e-13);
  BOOST_TEST(std::abs(Dense(p, 2, 2).cwiseProduct(yr).sum()) <= 1e-13);
  BOOST_TEST(std::abs(Dense(p, 0, 2).cwiseProduct(yr).sum() - 1e-6) <= 1e-12);
  BOOST_TEST(LambdaMin(yr) > 0.0);

  sdp::Solution sol;
  const sdp::SolverSummary s = sdp::Solve(p, sdp::SolverOptions{}, &sol);
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_TEST_REQUIRE(s.status == sdp::SolverStatus::kSolved);
  const Check c = CheckVerdict(p, 2, yr, s, sol);
  BOOST_TEST(c.ok, c.why);
  // The returned x alone: A(x) - F_0 is not PSD, by at least the certificate's amount.
  const MatrixXd ax = sol.x[0] * Dense(p, 1, 2) + sol.x[1] * Dense(p, 2, 2) - Dense(p, 0, 2);
  BOOST_TEST(LambdaMin(ax) <= -1e-6 / yr.trace() * (1.0 - 1e-6));
  BOOST_TEST(s.primal_infeasibility >= 3.9e-9);
  BOOST_TEST(s.primal_infeasibility <= 1e-8);
}

// A weakly feasible problem (order 2, m = 1): F_1 orthogonal to a rank-1 PSD Yr,
// F_0 = x0 F_1 - X0 with X0 >= 0 of rank 1 orthogonal to Yr, so x0 is feasible (X = X0)
// and every feasible X is singular. Trial 4775 of a 20,000-problem weakly feasible scan
// (std::mt19937 seed 777, the infeasible scan's generator with the construction above;
// docs/sdp-solver.md, "Certificate margin"), data printed with 17 digits. Before the
// margin guard the main-run ratio test declared PrimalInfeasible with a certificate of
// residual <= 1e-8 but tr(Y) = 3.7e16: margin 1 / tr(Y) = 2.7e-17, i.e. nothing at the
// data's precision (1e-16 ||F_0||). With the guard alone the run ended
// InsufficientProgress ("infeasible only at rounding level"); since the conjugate-gradient
// refinement of the end game's dual directions (docs/sdp-solver.md, "Method" 7) it no
// longer drifts towards that candidate and ends AlmostSolved at the feasible point
// (relative gap 1.5e-7, residuals ~1e-15 observed). The primal-side guard itself is
// tested by primal_ray_margin_guard below.
BOOST_AUTO_TEST_CASE(weakly_feasible_rounding_level_certificate_is_not_a_verdict) {
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kSymmetric, 2}};
  p.c = Eigen::VectorXd::Constant(1, -1.0);
  p.constraint_matrices = {
      {{0, 0, 0, -1.6160267455899082}, {0, 0, 1, 0.079507950827388818},
       {0, 1, 1, 0.19862476037820739}},
      {{0, 0, 0, 0.86725597362739526}, {0, 0, 1, 0.65082936472727759},
       {0, 1, 1, -0.66585748977421222}}};
  sdp::Solution sol;
  const sdp::SolverSummary s = sdp::Solve(p, sdp::SolverOptions{}, &sol);
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_TEST(s.status != sdp::SolverStatus::kPrimalInfeasible);
  BOOST_TEST(s.status == sdp::SolverStatus::kAlmostSolved);
  // No certificate candidate was considered.
  BOOST_TEST(s.certificate_margin == 0.0);
  const double norm_f0 = Dense(p, 0, 2).norm();
  // The returned x is feasible at the same level: lambda_min(x F_1 - F_0) = -1.1e-15
  // observed (x = -0.5718), asserted >= -1e-12 (1 + ||F_0||_F).
  const double lmin = LambdaMin(sol.x[0] * Dense(p, 1, 2) - Dense(p, 0, 2));
  BOOST_TEST_MESSAGE("lambda_min(x F_1 - F_0) = " << lmin << ", x = " << sol.x[0]);
  BOOST_TEST(lmin >= -1e-12 * (1.0 + norm_f0));
}

// The primal-side guard: x - 1 >= 0 and -x - 1 >= 0 (one diagonal block of order 2,
// F_1 = diag(1, -1), F_0 = diag(1, 1), c = 1) has no solution; Y = diag(1, 1) / 2 has
// tr(F_1 Y) = 0, tr(F_0 Y) = 1 and proves lambda_min(x F_1 - F_0) <= -1 / tr(Y) = -1 for
// every x: margin 1 (by hand). With certificate_margin_tolerance 0.6 (required margin
// 0.6 (1 + ||F_0||_F) = 1.45) every candidate is refused, in the main run and in phase 1.
BOOST_AUTO_TEST_CASE(primal_ray_margin_guard) {
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kDiagonal, 2}};
  p.c = Eigen::VectorXd::Constant(1, 1.0);
  p.constraint_matrices = {{{0, 0, 0, 1.0}, {0, 1, 1, 1.0}}, {{0, 0, 0, 1.0}, {0, 1, 1, -1.0}}};
  sdp::Solution sol;
  const sdp::SolverSummary s = sdp::Solve(p, sdp::SolverOptions{}, &sol);
  BOOST_TEST(s.status == sdp::SolverStatus::kPrimalInfeasible);
  BOOST_TEST(s.certificate_margin >= 1.0 - 1e-9);
  sdp::SolverOptions strict;
  strict.certificate_margin_tolerance = 0.6;
  const sdp::SolverSummary r = sdp::Solve(p, strict, &sol);
  BOOST_TEST(r.status != sdp::SolverStatus::kPrimalInfeasible);
  BOOST_TEST(r.message.find("infeasible only at rounding level") != std::string::npos);
  BOOST_TEST(r.certificate_margin > 0.0);
  BOOST_TEST(r.certificate_margin <= 0.6 * (1.0 + std::sqrt(2.0)));
}

// The dual-side guard: min -x s.t. x >= 0 (one diagonal block of order 1, F_1 = 1,
// F_0 = 0, c = -1) is unbounded; its dual (Y = -1, Y >= 0) infeasible. The primal ray
// x = 1 (c'x = -1) proves ||c - tr(F_1 Y)||_2 >= 1 / ||x||_2 = 1 for every Y >= 0: margin
// 1 (exact by hand), relative 1 / (1 + ||c||_2) = 0.5. With certificate_margin_tolerance
// 0.6 the same ray is refused (not a verdict); with the default it is DualInfeasible.
BOOST_AUTO_TEST_CASE(dual_ray_margin_guard) {
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kDiagonal, 1}};
  p.c = Eigen::VectorXd::Constant(1, -1.0);
  p.constraint_matrices = {{}, {{0, 0, 0, 1.0}}};
  sdp::Solution sol;
  const sdp::SolverSummary s = sdp::Solve(p, sdp::SolverOptions{}, &sol);
  BOOST_TEST(s.status == sdp::SolverStatus::kDualInfeasible);
  BOOST_TEST(s.certificate_margin == 1.0, boost::test_tools::tolerance(1e-12));
  sdp::SolverOptions strict;
  strict.certificate_margin_tolerance = 0.6;
  const sdp::SolverSummary r = sdp::Solve(p, strict, &sol);
  BOOST_TEST(r.status == sdp::SolverStatus::kInsufficientProgress);
  BOOST_TEST(r.message.find("infeasible only at rounding level") != std::string::npos);
  BOOST_TEST(r.certificate_margin == 1.0, boost::test_tools::tolerance(1e-12));
  strict.certificate_margin_tolerance = 0.0;
  std::string error;
  BOOST_TEST(!strict.IsValid(&error));
}

// The NT direction's certificate is the matrix its ray test checked. Problem 19562 of the
// random infeasible scan (ScanRandomInfeasible; n 2, m 1, eps 1e-2), data printed with 17
// digits: Yr has rank 1, tr(F_1 Yr) = 0, tr(F_0 Yr) = 1e-2, so the problem is infeasible
// by lambda_min(x F_1 - F_0) <= -1e-2 / tr(Yr) = -9.9e-3 for every x. Before the NT
// directions were symmetrised (docs/sdp-solver.md, "NT certificates") the NT run ended
// PrimalInfeasible at iteration 11 (projected ray) with certificate_residual 1.4e-14 read
// from Y's upper triangle, while Y was asymmetric by 4.0e-4 (||Y||_F = 101) and the whole
// matrix had residual ||(tr(F_1 Y))||_2 = 4.2e-4. Observed since: PrimalInfeasible at
// iteration 11 (plain ratio test), residual 3.9e-9, margin 9.899e-3.
BOOST_AUTO_TEST_CASE(nt_certificate_is_the_tested_matrix) {
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kSymmetric, 2}};
  p.c = Eigen::VectorXd::Constant(1, -1.0);
  p.constraint_matrices = {
      {{0, 0, 0, -3.7213610780257458}, {0, 0, 1, -4.0166869439909938},
       {0, 1, 1, -4.1915995013777954}},
      {{0, 0, 0, -1.1620295582023605}, {0, 0, 1, -1.4614294305477458},
       {0, 1, 1, -1.8379704417976395}},
  };
  MatrixXd yr(2, 2);
  yr << 0.61895269603282199, -0.49214920192869488, -0.49214920192869488, 0.39132366416933301;
  // The premise: tr(F_1 Yr) = 0 to rounding, tr(F_0 Yr) = 1e-2, Yr >= 0.
  BOOST_TEST(std::abs(Dense(p, 1, 2).cwiseProduct(yr).sum()) <= 1e-14);
  BOOST_TEST(std::abs(Dense(p, 0, 2).cwiseProduct(yr).sum() - 1e-2) <= 1e-14);
  BOOST_TEST(LambdaMin(yr) >= -1e-14);

  sdp::SolverOptions nt;
  nt.direction = sdp::SearchDirection::kNt;
  nt.retry_with_nt = false;
  sdp::Solution sol;
  const sdp::SolverSummary s = sdp::Solve(p, nt, &sol);
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_TEST_REQUIRE(s.status == sdp::SolverStatus::kPrimalInfeasible);
  const MatrixXd& y = sol.Y.blocks[0];
  BOOST_TEST((y - y.transpose()).cwiseAbs().maxCoeff() == 0.0);
  const Check c = CheckVerdict(p, 2, yr, s, sol);
  BOOST_TEST(c.ok, c.why);
  // The reported residual is the stored matrix's, to the rounding of evaluating it.
  const double residual = std::abs(Dense(p, 1, 2).cwiseProduct(y).sum());
  BOOST_TEST(std::abs(s.certificate_residual - residual) <= 1e-14 * Dense(p, 1, 2).norm() * y.norm());
  // About Yr's own margin 1e-2 / tr(Yr) = 9.898e-3.
  BOOST_TEST(s.certificate_margin >= 0.9e-2 / yr.trace());
}

// The random infeasible scan (ScanRandomInfeasible) with the default options.
// Observed with the default options when this test was added: 17265 PrimalInfeasible,
// 2470 DualInfeasible (both problems infeasible), 15 AlmostSolved, 1 Solved (the case
// above), 229 InsufficientProgress, 12 NumericalError, 8 MaxIterations; all 16
// Solved/AlmostSolved have eps <= 1e-5 and a bound below the tolerance they met
// (largest bound 2.4e-7 against 1e-5; docs/sdp-solver.md). With the phase-1 ray cleanup
// 97 of the 99 runs whose phase 1 gave t* > 0 with a residual above 1e-8 are certified:
// 17362 PrimalInfeasible, 144 InsufficientProgress, 0 NumericalError, the rest unchanged.
// With the NT retry keeping its verdicts (25 December 2026): 17452 PrimalInfeasible, 16
// AlmostSolved, 42 InsufficientProgress, 1 NumericalError, 14 MaxIterations.
BOOST_AUTO_TEST_CASE(random_infeasible_verdicts_are_consistent, *boost::unit_test::label("heavy")) {
  const InfeasibleScan scan = ScanRandomInfeasible(sdp::SolverOptions{});
  BOOST_TEST(scan.wrong == 0);
  // DualInfeasible verdicts are right too (their dual is infeasible as well: the ray is
  // checked above). The certified count (17452 observed; 17362 without the NT retry's
  // certificates, 17265 without the phase-1 ray cleanup) must not fall back.
  BOOST_TEST(scan.counts[static_cast<int>(sdp::SolverStatus::kPrimalInfeasible)] >= 17440);
}

// The same scan with the NT direction alone (no HKM run, so no NT retry). Before the NT
// directions were symmetrised (docs/sdp-solver.md, "NT certificates"), 481 of its 17552
// PrimalInfeasible verdicts had a certificate residual above the tolerance: Y had drifted
// from symmetry, the ray tests read tr(F_i Y) from its upper triangle and its Cholesky
// factor from the lower, while the certificate is the whole matrix. Observed since:
// 17474 PrimalInfeasible, 2444 DualInfeasible, 10 AlmostSolved, 1 Solved,
// 46 InsufficientProgress, 17 MaxIterations, 8 NumericalError; no wrong verdict.
BOOST_AUTO_TEST_CASE(random_infeasible_nt_verdicts_are_consistent,
                     *boost::unit_test::label("heavy")) {
  sdp::SolverOptions nt;
  nt.direction = sdp::SearchDirection::kNt;
  nt.retry_with_nt = false;
  const InfeasibleScan scan = ScanRandomInfeasible(nt);
  BOOST_TEST(scan.wrong == 0);
  BOOST_TEST(scan.counts[static_cast<int>(sdp::SolverStatus::kPrimalInfeasible)] >= 17450);
}

BOOST_AUTO_TEST_SUITE_END()
