// The phase-1 fallback of the SDP solver (docs/sdp-solver.md, "Infeasibility
// detection"): a barely primal infeasible problem on which the main run ends undecided,
// so only phase 1 produces the certificate.
#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <boost/test/unit_test.hpp>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/solver.h"

namespace sdp = rampart::sdp;

namespace {

/// tr(F_k Y) for the symmetric-block problem p (entries in the upper triangle).
double TraceProduct(const sdp::Problem& p, int k, const sdp::BlockMatrix& y) {
  double s = 0.0;
  for (const sdp::Entry& e : p.constraint_matrices[k]) {
    s += (e.row == e.col ? 1.0 : 2.0) * e.value * y.blocks[e.block](e.row, e.col);
  }
  return s;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(sdp_phase_one_test)

// One 2x2 block, one variable, eps = 1e-4:
//   F_1 = [[0, 1], [1, 1]],  F_0 = [[eps, 1], [1, -1]],  c = 1.
// Primal infeasible: X = x F_1 - F_0 = [[-eps, x - 1], [x - 1, x + 1]] has X_11 = -eps < 0
// for every x. Strongly so: Y* = E11 is a ray (Y* >= 0, tr(F_1 Y*) = 0, tr(F_0 Y*) = eps),
// and the certificate Y* / eps has tr(F_0 .) = 1 and residual exactly 0 (it is not the
// only one: any Y >= 0 with Y_22 = -2 Y_12 and eps Y_11 + 4 Y_12 = 1 is one). Phase 1,
// min t s.t. x F_1 + t I - F_0 = [[t - eps, x - 1], [x - 1, x + 1 + t]] >= 0, has
// t* = eps (at x = 1) and the dual optimum Y* = E11.
//
// Why the main-run tests cannot decide: the dual is feasible (2 Y_12 + Y_22 = 1), and on
// it tr(F_0 Y) = eps Y_11 + 2 Y_12 - Y_22 = eps Y_11 + 1 - 2 Y_22 while ||A*(Y)|| = c = 1.
// The plain ratio test ||A*(Y)|| / tr(F_0 Y) <= 1e-8 needs Y_11 >= 1e12, and the
// projected-ray screen (ratio <= 1e-2) needs tr(F_0 Y) >= 100, i.e. Y_11 >= ~1e6. The
// dual objective grows only with eps Y_11: on the solver's iterates it stays below 3.5
// (both step lengths are 1e-3 or less from iteration 8 on) and the main run ends
// InsufficientProgress at iteration 14 (observed with the default options when this test
// was added; the loop below asserts the bound). The DualInfeasible test needs
// c'x = x < 0, and x stays ~1. Meanwhile the relative primal infeasibility is at least
// |P_11| / (1 + ||F_0||_F) >= eps / (1 + sqrt(3 + eps^2)) = 3.7e-5 > 1e-5 (P_11 =
// -eps - X_11 with X_11 > 0), so the phase-1 condition holds. Without phase 1 the status
// would be InsufficientProgress and this test fails.
BOOST_AUTO_TEST_CASE(barely_infeasible_needs_phase_one) {
  constexpr double kEps = 1e-4;
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kSymmetric, 2}};
  p.c = Eigen::VectorXd::Constant(1, 1.0);
  p.constraint_matrices = {
      {{0, 0, 0, kEps}, {0, 0, 1, 1.0}, {0, 1, 1, -1.0}},  // F_0
      {{0, 0, 1, 1.0}, {0, 1, 1, 1.0}},                    // F_1
  };
  sdp::Solution s;
  const sdp::SolverSummary summary = sdp::Solve(p, sdp::SolverOptions{}, &s);
  BOOST_TEST_MESSAGE(summary.FullReport());
  BOOST_TEST(summary.status == sdp::SolverStatus::kPrimalInfeasible);
  BOOST_TEST(summary.phase_one_ran);
  BOOST_TEST(summary.phase_one_iterations >= 1);
  BOOST_TEST(summary.phase_one_iterations < summary.iterations);
  BOOST_TEST(summary.message.find("phase 1") != std::string::npos);
  BOOST_TEST(summary.FullReport().find("phase 1                ran") != std::string::npos);
  BOOST_TEST(summary.BriefReport().find("phase 1:") != std::string::npos);
  // The log holds the main run's rows (iterations 0..k) then phase 1's (0..k1).
  const int main_rows =
      static_cast<int>(summary.log.size()) - (summary.phase_one_iterations + 1);
  BOOST_TEST_REQUIRE(main_rows >= 1);
  // The premise above: the main run's dual objective stayed far below the projected-ray
  // screen's 100 ||c||.
  for (int k = 0; k < main_rows; ++k) BOOST_TEST(summary.log[k].dual_objective < 100.0);

  // The certificate, checked from the problem data: Y >= 0, tr(F_0 Y) = 1, tr(F_1 Y) ~ 0.
  BOOST_TEST_REQUIRE(s.Y.blocks.size() == 1u);
  const Eigen::MatrixXd& y = s.Y.blocks[0];
  BOOST_TEST_REQUIRE(y.rows() == 2);
  BOOST_TEST(std::abs(y(0, 1) - y(1, 0)) <= 1e-15 * y.norm());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(y, Eigen::EigenvaluesOnly);
  BOOST_TEST(eig.eigenvalues()(0) >= 0.0);
  BOOST_TEST(std::abs(TraceProduct(p, 0, s.Y) - 1.0) <= 1e-12);
  const double residual = std::abs(TraceProduct(p, 1, s.Y));
  BOOST_TEST(residual <= 1e-8);
  BOOST_TEST(summary.certificate_residual <= 1e-8);
  BOOST_TEST(std::abs(summary.certificate_residual - residual) <= 1e-12);
  // Every certificate has Y_22 = -2 Y_12 (tr(F_1 Y) = 0) and eps Y_11 + 4 Y_12 = 1
  // (tr(F_0 Y) = 1), so Y_22 = (eps Y_11 - 1) / 2 >= 0 needs Y_11 >= 1 / eps.
  BOOST_TEST(y(0, 0) >= (1.0 - 1e-6) / kEps);
}

// Phase-1 ray cleanup (docs/sdp-solver.md, "Infeasibility detection"). Problem 556 of the
// random scan in sdp_near_infeasible_test (data printed with 17 digits): one 3x3 block,
// three variables, F_i orthogonal to the rank-1 Yr below and tr(F_0 Yr) = 1e-6, so Yr is
// (up to scale) the only ray: {Y : tr(F_i Y) = 0} meets the PSD cone only along Yr, and
// every certificate is close to Yr / 1e-6 (||.||_F ~ 1.7e6). Observed when the cleanup was
// added: the main run ends InsufficientProgress, phase 1 reaches t* = 5.81e-7 in 9
// iterations, and Y* / t* has residual 1.15e-4 (the phase-1 dual residual ~3e-11 divided
// by t*); without the cleanup the status stays InsufficientProgress. The cleanup (Gauss-
// Newton on the rank-1 factor) gives residual <= 1e-8.
BOOST_AUTO_TEST_CASE(phase_one_ray_cleanup_rank_one_certificate) {
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kSymmetric, 3}};
  p.c = Eigen::Vector3d(0.0, 3.0, 1.0);
  p.constraint_matrices = {
      {{0, 0, 0, 2.5101877101633669}, {0, 0, 1, -2.0994283621302965},
       {0, 0, 2, 0.16956605632232974}, {0, 1, 1, -0.26299040798077722},
       {0, 1, 2, 0.30121498362883559}, {0, 2, 2, 4.968712761012287}},
      {{0, 0, 0, 5.924855603891868}, {0, 0, 1, -2.6467937101225942},
       {0, 0, 2, 1.3981996241277528}, {0, 1, 1, -7.3891031799714426},
       {0, 1, 2, -3.0612418602009468}, {0, 2, 2, 1.9903610002849434}},
      {{0, 0, 0, -3.6624306736653596}, {0, 0, 1, 2.796726530816084},
       {0, 0, 2, -0.84677836812878082}, {0, 1, 1, -0.32546235343519347},
       {0, 1, 2, 5.2913823779166922}, {0, 2, 2, -3.0328348158141951}},
      {{0, 0, 0, -3.5127600875903169}, {0, 0, 1, 5.1915298069209559},
       {0, 0, 2, -2.5485508456705297}, {0, 1, 1, -6.1855718928230008},
       {0, 1, 2, -0.029207594546838037}, {0, 2, 2, -1.0045970516667961}},
  };
  Eigen::Matrix3d yr;
  yr << 1.2559842004717612, 0.75558472314893388, 0.11892324804041474,  //
      0.75558472314893388, 0.45455052192663875, 0.071542770532334446,  //
      0.11892324804041474, 0.071542770532334446, 0.01126028410163905;
  sdp::BlockMatrix yrb;
  yrb.blocks = {yr};
  // The premise: Yr is a ray with tr(F_0 Yr) = 1e-6.
  for (int i = 1; i <= 3; ++i) BOOST_TEST(std::abs(TraceProduct(p, i, yrb)) <= 1e-14);
  BOOST_TEST(std::abs(TraceProduct(p, 0, yrb) - 1e-6) <= 1e-14);

  sdp::Solution s;
  const sdp::SolverSummary summary = sdp::Solve(p, sdp::SolverOptions{}, &s);
  BOOST_TEST_MESSAGE(summary.FullReport());
  BOOST_TEST_REQUIRE(summary.status == sdp::SolverStatus::kPrimalInfeasible);
  BOOST_TEST(summary.phase_one_ran);
  BOOST_TEST(summary.message.find("cleaned up from residual") != std::string::npos);
  // The certificate from the data: positive definite (Cholesky), tr(F_0 Y) = 1, residual
  // <= 1e-8 evaluated in long double (the double evaluation's rounding is
  // ~n^2 u ||F_i|| ||Y|| ~ 1e-8 here).
  const Eigen::MatrixXd& y = s.Y.blocks[0];
  BOOST_TEST(Eigen::LLT<Eigen::MatrixXd>(y).info() == Eigen::Success);
  auto trace_long = [&](int k) {
    long double v = 0.0L;
    for (const sdp::Entry& e : p.constraint_matrices[k]) {
      v += (e.row == e.col ? 1.0L : 2.0L) * static_cast<long double>(e.value) *
           static_cast<long double>(y(e.row, e.col));
    }
    return static_cast<double>(v);
  };
  BOOST_TEST(std::abs(trace_long(0) - 1.0) <= 1e-8);
  double r2 = 0.0;
  for (int i = 1; i <= 3; ++i) r2 += trace_long(i) * trace_long(i);
  BOOST_TEST(std::sqrt(r2) <= 1e-8);
  BOOST_TEST(summary.certificate_residual <= 1e-8);
  // It is the ray: Y = Yr / 1e-6 to 1e-6 relative.
  BOOST_TEST((y - yr / 1e-6).norm() <= 1e-6 * y.norm());
}

// A problem the main run decides must not start phase 1 (infp1-like 2x2 case of
// sdp_analytic_test: the ratio test fires in the main run).
BOOST_AUTO_TEST_CASE(phase_one_not_run_when_main_run_decides) {
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kSymmetric, 2}};
  p.c = Eigen::VectorXd::Constant(1, 1.0);
  p.constraint_matrices = {{{0, 0, 1, -1.0}}, {{0, 0, 0, 1.0}, {0, 1, 1, -1.0}}};
  const sdp::SolverSummary summary = sdp::Solve(p, sdp::SolverOptions{}, nullptr);
  BOOST_TEST(summary.status == sdp::SolverStatus::kPrimalInfeasible);
  BOOST_TEST(!summary.phase_one_ran);
  BOOST_TEST(summary.phase_one_iterations == 0);
  BOOST_TEST(summary.phase_one_status == sdp::SolverStatus::kNotRun);
  BOOST_TEST(summary.FullReport().find("phase 1                not run") != std::string::npos);
}

BOOST_AUTO_TEST_SUITE_END()
