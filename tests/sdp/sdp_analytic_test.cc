// Small SDPs in SDPA form with analytic solutions (derivations beside each case):
//   primal  min c'x  s.t.  X = sum_i F_i x_i - F_0 >= 0;  dual  max tr(F_0 Y), tr(F_i Y) = c_i.
#include <cmath>
#include <string>

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/solver.h"

namespace sdp = rampart::sdp;

namespace {

sdp::Problem MakeProblem(std::vector<sdp::BlockStructure> blocks, std::vector<double> c) {
  sdp::Problem p;
  p.blocks = std::move(blocks);
  p.c = Eigen::Map<Eigen::VectorXd>(c.data(), static_cast<Eigen::Index>(c.size()));
  p.constraint_matrices.assign(c.size() + 1, {});
  return p;
}
void Add(sdp::Problem* p, int matrix, int block, int row, int col, double value) {
  p->constraint_matrices[matrix].push_back(sdp::Entry{block, row, col, value});
}
constexpr sdp::BlockStructure Sym(int n) { return {sdp::BlockType::kSymmetric, n}; }
constexpr sdp::BlockStructure Diag(int n) { return {sdp::BlockType::kDiagonal, n}; }

/// min c'x s.t. x1 >= 1, x2 >= 2, x1 + x2 >= 4, as one diagonal block.
sdp::Problem BoundedLp(std::vector<double> c) {
  sdp::Problem p = MakeProblem({Diag(3)}, std::move(c));
  Add(&p, 0, 0, 0, 0, 1.0);
  Add(&p, 0, 0, 1, 1, 2.0);
  Add(&p, 0, 0, 2, 2, 4.0);
  Add(&p, 1, 0, 0, 0, 1.0);
  Add(&p, 1, 0, 2, 2, 1.0);
  Add(&p, 2, 0, 1, 1, 1.0);
  Add(&p, 2, 0, 2, 2, 1.0);
  return p;
}

// The analytic optima are exact; the solver stops at relative gap 1e-8, so the
// objectives agree to ~1e-7 relative.
constexpr double kObjectiveTolerance = 1e-7;

}  // namespace

BOOST_AUTO_TEST_SUITE(sdp_analytic_test)

// LP as one diagonal block: min x1 + 2 x2 s.t. x1 >= 1, x2 >= 2, x1 + x2 >= 4.
// The vertex (2, 2) is optimal: value 6. Dual: max y1 + 2 y2 + 4 y3 s.t. y1 + y3 = 1,
// y2 + y3 = 2, y >= 0, i.e. 5 + y3 with y3 <= 1: value 6 at y = (0, 1, 1). Unique x.
BOOST_AUTO_TEST_CASE(lp_only) {
  const sdp::Problem p = BoundedLp({1.0, 2.0});
  sdp::Solution s;
  const sdp::SolverSummary summary = sdp::Solve(p, sdp::SolverOptions{}, &s);
  BOOST_TEST_MESSAGE(summary.BriefReport());
  BOOST_TEST(summary.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(summary.primal_objective == 6.0, boost::test_tools::tolerance(kObjectiveTolerance));
  BOOST_TEST(summary.dual_objective == 6.0, boost::test_tools::tolerance(kObjectiveTolerance));
  BOOST_TEST(std::abs(s.x[0] - 2.0) < 1e-6);
  BOOST_TEST(std::abs(s.x[1] - 2.0) < 1e-6);
  BOOST_TEST(std::abs(s.Y.blocks[0](2, 0) - 1.0) < 1e-6);
  BOOST_TEST(summary.iterations <= 40);
}

// Single free variable: min x s.t. [[x, 1], [1, x]] >= 0 (F_1 = I, F_0 = -(E12 + E21)).
// Eigenvalues x +- 1, so x >= 1: value 1. Dual: max -2 Y12 s.t. tr Y = 1, Y >= 0:
// Y = [[1, -1], [-1, 1]] / 2, value 1.
BOOST_AUTO_TEST_CASE(single_free_variable) {
  sdp::Problem p = MakeProblem({Sym(2)}, {1.0});
  Add(&p, 0, 0, 0, 1, -1.0);
  Add(&p, 1, 0, 0, 0, 1.0);
  Add(&p, 1, 0, 1, 1, 1.0);
  sdp::Solution s;
  const sdp::SolverSummary summary = sdp::Solve(p, sdp::SolverOptions{}, &s);
  BOOST_TEST(summary.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(summary.primal_objective == 1.0, boost::test_tools::tolerance(kObjectiveTolerance));
  BOOST_TEST(std::abs(s.x[0] - 1.0) < 1e-7);
  BOOST_TEST(std::abs(s.Y.blocks[0](0, 1) + 0.5) < 1e-6);
}

// 2x2 SDP: min x1 + x2 s.t. [[x1, 1], [1, x2]] >= 0, i.e. x1, x2 >= 0 and x1 x2 >= 1,
// minimised at (1, 1): value 2. Dual: max -2 Y12 s.t. Y11 = Y22 = 1: Y12 = -1, value 2.
// The same problem is solved in both directions (HKM and NT).
BOOST_AUTO_TEST_CASE(two_by_two_sdp_both_directions) {
  sdp::Problem p = MakeProblem({Sym(2)}, {1.0, 1.0});
  Add(&p, 0, 0, 0, 1, -1.0);
  Add(&p, 1, 0, 0, 0, 1.0);
  Add(&p, 2, 0, 1, 1, 1.0);
  for (sdp::SearchDirection d : {sdp::SearchDirection::kHkm, sdp::SearchDirection::kNt}) {
    sdp::SolverOptions options;
    options.direction = d;
    sdp::Solution s;
    const sdp::SolverSummary summary = sdp::Solve(p, options, &s);
    BOOST_TEST_MESSAGE(ToString(d) << ": " << summary.BriefReport());
    BOOST_TEST(summary.status == sdp::SolverStatus::kSolved);
    BOOST_TEST(summary.direction == d);
    BOOST_TEST(summary.primal_objective == 2.0, boost::test_tools::tolerance(kObjectiveTolerance));
    BOOST_TEST(summary.dual_objective == 2.0, boost::test_tools::tolerance(kObjectiveTolerance));
    BOOST_TEST(std::abs(s.x[0] - 1.0) < 1e-6);
    BOOST_TEST(std::abs(s.x[1] - 1.0) < 1e-6);
  }
}

// Degenerate LP: min x1 + x2 s.t. x1 >= 1, x2 >= 2, x1 + x2 >= 4. Every point of the
// segment x1 + x2 = 4, 1 <= x1 <= 2 is optimal (value 4); the dual y = (0, 0, 1) is
// unique. The interior-point method converges to the analytic centre of the face.
BOOST_AUTO_TEST_CASE(degenerate_lp_with_optimal_face) {
  const sdp::Problem p = BoundedLp({1.0, 1.0});
  sdp::Solution s;
  const sdp::SolverSummary summary = sdp::Solve(p, sdp::SolverOptions{}, &s);
  BOOST_TEST(summary.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(summary.primal_objective == 4.0, boost::test_tools::tolerance(kObjectiveTolerance));
  BOOST_TEST(s.x[0] >= 1.0 - 1e-6);
  BOOST_TEST(s.x[0] <= 2.0 + 1e-6);
  BOOST_TEST(std::abs(s.x[0] + s.x[1] - 4.0) < 1e-6);
}

// Primal infeasible: [[x, 1], [1, -x]] >= 0 needs x >= 0, -x >= 0 and -x^2 - 1 >= 0.
// F_1 = diag(1, -1), F_0 = -(E12 + E21). Certificate: Y = [[1, -1], [-1, 1]] / 2 >= 0 with
// tr(F_1 Y) = 0 and tr(F_0 Y) = 1.
BOOST_AUTO_TEST_CASE(primal_infeasible) {
  sdp::Problem p = MakeProblem({Sym(2)}, {1.0});
  Add(&p, 0, 0, 0, 1, -1.0);
  Add(&p, 1, 0, 0, 0, 1.0);
  Add(&p, 1, 0, 1, 1, -1.0);
  sdp::Solution s;
  const sdp::SolverSummary summary = sdp::Solve(p, sdp::SolverOptions{}, &s);
  BOOST_TEST_MESSAGE(summary.BriefReport());
  BOOST_TEST(summary.status == sdp::SolverStatus::kPrimalInfeasible);
  const Eigen::MatrixXd& Y = s.Y.blocks[0];
  // Check the ray independently: Y >= 0, tr(F_0 Y) = 1, tr(F_1 Y) ~ 0.
  BOOST_TEST(Y(0, 0) >= 0.0);
  BOOST_TEST(Y(0, 0) * Y(1, 1) - Y(0, 1) * Y(0, 1) >= -1e-10);
  BOOST_TEST(std::abs(-2.0 * Y(0, 1) - 1.0) < 1e-12);
  BOOST_TEST(std::abs(Y(0, 0) - Y(1, 1)) <= 1e-8);
  BOOST_TEST(summary.certificate_residual <= 1e-8);
}

// Dual infeasible (primal unbounded): min -x1 s.t. [[x1, 1], [1, x2]] >= 0; x1 -> inf
// with x2 = 1 / x1 stays feasible. Dual: tr(E11 Y) = -1 contradicts Y >= 0.
// Ray: x = (1, 0): sum F_i x_i = E11 >= 0, c'x = -1.
BOOST_AUTO_TEST_CASE(dual_infeasible) {
  sdp::Problem p = MakeProblem({Sym(2)}, {-1.0, 0.0});
  Add(&p, 0, 0, 0, 1, -1.0);
  Add(&p, 1, 0, 0, 0, 1.0);
  Add(&p, 2, 0, 1, 1, 1.0);
  sdp::Solution s;
  const sdp::SolverSummary summary = sdp::Solve(p, sdp::SolverOptions{}, &s);
  BOOST_TEST_MESSAGE(summary.BriefReport());
  BOOST_TEST(summary.status == sdp::SolverStatus::kDualInfeasible);
  BOOST_TEST(std::abs(-s.x[0] - (-1.0)) < 1e-12);  // c'x = -1
  BOOST_TEST(s.x[1] >= -1e-8);                      // diag(x1, x2) >= 0
  BOOST_TEST(summary.certificate_residual <= 1e-8);
}

// K independent copies of the 2x2 SDP above in K blocks (value 2K). M is block
// diagonal (density 2/m), so the automatic choice is CHOLMOD; the dense path must agree.
BOOST_AUTO_TEST_CASE(sparse_schur_matches_dense) {
  const int k = 60;
  std::vector<sdp::BlockStructure> blocks(k, Sym(2));
  sdp::Problem p = MakeProblem(blocks, std::vector<double>(2 * k, 1.0));
  for (int b = 0; b < k; ++b) {
    Add(&p, 0, b, 0, 1, -1.0);
    Add(&p, 2 * b + 1, b, 0, 0, 1.0);
    Add(&p, 2 * b + 2, b, 1, 1, 1.0);
  }
  sdp::SolverOptions automatic;
  const sdp::SolverSummary a = sdp::Solve(p, automatic, nullptr);
  BOOST_TEST(a.schur_factorization_used == sdp::SchurFactorization::kSparseCholmod);
  BOOST_TEST(a.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(a.primal_objective == 2.0 * k, boost::test_tools::tolerance(kObjectiveTolerance));
  sdp::SolverOptions dense;
  dense.schur_factorization = sdp::SchurFactorization::kDenseCholesky;
  const sdp::SolverSummary d = sdp::Solve(p, dense, nullptr);
  BOOST_TEST(d.schur_factorization_used == sdp::SchurFactorization::kDenseCholesky);
  BOOST_TEST(d.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(d.primal_objective == a.primal_objective, boost::test_tools::tolerance(1e-8));
  BOOST_TEST(a.FullReport().find("CHOLMOD") != std::string::npos);
}

// A graph-partitioning-like SDP (gpp's shape): max tr(F_0 Y) s.t. 1'Y1 = 1 (a dense
// F_1, listed first) and diag(Y) = 1 (F_{1+i} = e_i e_i'). Y = (1 + 1/n) I - J/n is
// strictly feasible. The dense path pairs the parts by entry count (the dense F_1 last,
// written to the other triangle of M); CHOLMOD's path keeps the constraint order, so
// the two form M in different orders and must agree.
BOOST_AUTO_TEST_CASE(dense_pairing_order_matches_constraint_order) {
  const int n = 12;
  sdp::Problem p = MakeProblem({Sym(n)}, [&] {
    std::vector<double> c(n + 1, 1.0);
    return c;
  }());
  for (int r = 0; r < n; ++r) {
    for (int col = r; col < n; ++col) {
      Add(&p, 0, 0, r, col, std::cos(1.0 + r * col + 0.5 * r));  // F_0, deterministic
      Add(&p, 1, 0, r, col, 1.0);                                  // F_1 = J
    }
    Add(&p, 2 + r, 0, r, r, 1.0);
  }
  sdp::SolverOptions dense;
  dense.schur_factorization = sdp::SchurFactorization::kDenseCholesky;
  const sdp::SolverSummary d = sdp::Solve(p, dense, nullptr);
  sdp::SolverOptions sparse;
  sparse.schur_factorization = sdp::SchurFactorization::kSparseCholmod;
  const sdp::SolverSummary s = sdp::Solve(p, sparse, nullptr);
  BOOST_TEST_MESSAGE(d.BriefReport() << "\n" << s.BriefReport());
  BOOST_TEST(d.schur_factorization_used == sdp::SchurFactorization::kDenseCholesky);
  BOOST_TEST(s.schur_factorization_used == sdp::SchurFactorization::kSparseCholmod);
  BOOST_TEST(d.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(s.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(d.primal_objective == s.primal_objective, boost::test_tools::tolerance(1e-8));
  BOOST_TEST(d.dual_objective == s.dual_objective, boost::test_tools::tolerance(1e-8));
}

BOOST_AUTO_TEST_CASE(options_and_status_names) {
  std::string error;
  sdp::SolverOptions o;
  BOOST_TEST(o.IsValid(&error));
  o.relative_gap_tolerance = -1.0;
  BOOST_TEST(!o.IsValid(&error));
  BOOST_TEST(error.find("relative_gap_tolerance") != std::string::npos);
  o = sdp::SolverOptions{};
  o.reduced_relative_gap_tolerance = 1e-10;  // tighter than the regular one
  BOOST_TEST(!o.IsValid(&error));
  o = sdp::SolverOptions{};
  o.max_iterations = 0;
  BOOST_TEST(!o.IsValid(&error));
  o = sdp::SolverOptions{};
  o.dense_gram_max_order = -1;
  BOOST_TEST(!o.IsValid(&error));
  BOOST_TEST(error.find("dense_gram_max_order") != std::string::npos);
  for (sdp::SolverStatus s :
       {sdp::SolverStatus::kNotRun, sdp::SolverStatus::kSolved, sdp::SolverStatus::kAlmostSolved,
        sdp::SolverStatus::kPrimalInfeasible, sdp::SolverStatus::kDualInfeasible,
        sdp::SolverStatus::kMaxIterations, sdp::SolverStatus::kMaxTime,
        sdp::SolverStatus::kNumericalError, sdp::SolverStatus::kInsufficientProgress}) {
    sdp::SolverStatus parsed = sdp::SolverStatus::kNotRun;
    BOOST_TEST(sdp::FromString(sdp::ToString(s), &parsed));
    BOOST_TEST((parsed == s));
  }
  sdp::SolverStatus parsed;
  BOOST_TEST(!sdp::FromString("solved-ish", &parsed));
  // Invalid problem: index outside its block.
  sdp::Problem p = MakeProblem({Sym(2)}, {1.0});
  Add(&p, 1, 0, 0, 2, 1.0);
  BOOST_TEST(!p.IsValid(&error));
  BOOST_CHECK_THROW(sdp::Solve(p, sdp::SolverOptions{}, nullptr), std::invalid_argument);
}

// The predicates callers use instead of comparing status values (solver.h).
BOOST_AUTO_TEST_CASE(status_predicates) {
  using S = sdp::SolverStatus;
  for (S s : {S::kNotRun, S::kSolved, S::kAlmostSolved, S::kPrimalInfeasible, S::kDualInfeasible,
              S::kMaxIterations, S::kMaxTime, S::kNumericalError, S::kInsufficientProgress}) {
    BOOST_TEST(sdp::IsSolutionUsable(s) == (s == S::kSolved || s == S::kAlmostSolved), ToString(s));
    BOOST_TEST(sdp::IsInfeasible(s) == (s == S::kPrimalInfeasible || s == S::kDualInfeasible),
               ToString(s));
  }
}

// One JSON form of the summary: the keys of `rampart sdp --json` (docs/sdp-solver.md),
// certificate_residual only with a certificate.
BOOST_AUTO_TEST_CASE(summary_json_keys) {
  sdp::Problem p = MakeProblem({Sym(2)}, {1.0, 1.0});
  Add(&p, 0, 0, 0, 1, -1.0);
  Add(&p, 1, 0, 0, 0, 1.0);
  Add(&p, 2, 0, 1, 1, 1.0);
  const sdp::SolverSummary s = sdp::Solve(p, sdp::SolverOptions{}, nullptr);
  BOOST_TEST_REQUIRE(s.status == sdp::SolverStatus::kSolved);
  const nlohmann::json j = s.ToJson();
  for (const char* key :
       {"status", "message", "primal_objective", "dual_objective", "relative_gap",
        "primal_infeasibility", "dual_infeasibility", "iterations", "solve_seconds",
        "schur_seconds", "factorization_seconds", "step_seconds", "dimacs_errors", "direction",
        "schur_factorization", "schur_density", "factorization_retries", "num_variables",
        "total_dimension", "phase_one_ran", "phase_one_status", "phase_one_iterations",
        "nt_retry_ran", "nt_retry_status", "nt_retry_iterations", "start_retry_ran",
        "start_retry_status", "start_retry_iterations", "certificate_margin", "chordal_used",
        "num_cliques", "largest_clique", "overlap_variables", "sparse_path"}) {
    BOOST_TEST(j.contains(key), key);
  }
  BOOST_TEST(j.size() == 34u);
  BOOST_TEST(!j.contains("certificate_residual"));
  BOOST_TEST(j.at("status").get<std::string>() == "Solved");
  BOOST_TEST(j.at("iterations").get<int>() == s.iterations);
  BOOST_TEST(j.at("primal_objective").get<double>() == s.primal_objective);
  sdp::SolverSummary infeasible = s;
  infeasible.status = sdp::SolverStatus::kDualInfeasible;
  infeasible.certificate_residual = 0.25;
  BOOST_TEST(infeasible.ToJson().at("certificate_residual").get<double>() == 0.25);
}

BOOST_AUTO_TEST_CASE(max_iterations_is_reported) {
  sdp::Problem p = MakeProblem({Sym(2)}, {1.0, 1.0});
  Add(&p, 0, 0, 0, 1, -1.0);
  Add(&p, 1, 0, 0, 0, 1.0);
  Add(&p, 2, 0, 1, 1, 1.0);
  sdp::SolverOptions o;
  o.max_iterations = 2;
  const sdp::SolverSummary s = sdp::Solve(p, o, nullptr);
  BOOST_TEST(s.status == sdp::SolverStatus::kMaxIterations);
  BOOST_TEST(s.iterations == 2);
  BOOST_TEST(s.log.size() == 3u);  // iterations 0, 1, 2
}

BOOST_AUTO_TEST_SUITE_END()
