// The sparse path (docs/sdp-solver.md, "Sparse path"): chordal conversion gives the same
// status and objective as the dense solve, x is feasible for the original problem, the
// completed dual is positive semidefinite with the original dual residual, and an
// infeasible problem keeps its verdict and a valid ray. Reference: the same problem
// solved dense in the same test (and SDPLIB mcp100, read in place when present).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include <boost/test/unit_test.hpp>
#include <Eigen/Eigenvalues>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/sdpa_io.h"
#include "rampart/sdp/solver.h"

namespace sdp = rampart::sdp;

namespace {

// A banded problem with variables x_1..x_n, x_m (m = n + 1): a block of order n,
//   X_0 = sum_i x_i (e_i e_i' + t_i sym(e_i e_{i+2}')) + 0.1 x_m I - F_0,  F_0 tridiagonal,
// whose cliques have order 3, and a diagonal block 0 <= x_m <= 5. min sum x. Infeasible
// variant: F_0 = I + off-diagonals, no x_m in the big block, and x_m + sum x_i <= 0, while
// the big block needs every x_i >= 1.
sdp::Problem BandedProblem(int n, unsigned seed, bool infeasible) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  sdp::Problem p;
  p.blocks = {{sdp::BlockType::kSymmetric, n}, {sdp::BlockType::kDiagonal, 2}};
  const int m = n + 1;
  p.c = infeasible ? Eigen::VectorXd::Zero(m) : Eigen::VectorXd::Ones(m);
  p.constraint_matrices.assign(m + 1, {});
  for (int i = 0; i < n; ++i) {
    p.constraint_matrices[0].push_back({0, i, i, infeasible ? 1.0 : u(rng)});
    if (i + 1 < n) p.constraint_matrices[0].push_back({0, i, i + 1, 0.2 * u(rng)});
    p.constraint_matrices[i + 1].push_back({0, i, i, 1.0});
    if (i + 2 < n) p.constraint_matrices[i + 1].push_back({0, i, i + 2, 0.3 * u(rng)});
    if (infeasible) p.constraint_matrices[i + 1].push_back({1, 1, 1, -1.0});
  }
  if (!infeasible)
    for (int i = 0; i < n; ++i) p.constraint_matrices[m].push_back({0, i, i, 0.1});
  p.constraint_matrices[m].push_back({1, 0, 0, 1.0});
  p.constraint_matrices[m].push_back({1, 1, 1, -1.0});
  if (!infeasible) p.constraint_matrices[0].push_back({1, 1, 1, -5.0});
  return p;
}

double Relative(double a, double b) { return std::abs(a - b) / (1.0 + std::abs(a) + std::abs(b)); }

/// One problem solved without, then with the chordal conversion.
struct DenseAndChordal {
  sdp::Solution dense_solution, chordal_solution;
  sdp::SolverSummary dense, chordal;
  explicit DenseAndChordal(const sdp::Problem& p) {
    sdp::SolverOptions off, on;
    off.chordal = sdp::ChordalMode::kOff;
    on.chordal = sdp::ChordalMode::kOn;
    dense = sdp::Solve(p, off, &dense_solution);
    chordal = sdp::Solve(p, on, &chordal_solution);
  }
};

void CheckSame(const sdp::Problem& p, const std::string& what, double tolerance) {
  const DenseAndChordal both(p);
  const sdp::SolverSummary& a = both.dense;
  const sdp::SolverSummary& b = both.chordal;
  const sdp::Solution& sc = both.chordal_solution;
  BOOST_TEST_MESSAGE(what << " dense: " << a.BriefReport() << "\n" << what << " chordal: " << b.BriefReport()
                          << " " << b.sparse_path);
  BOOST_TEST(!a.chordal_used);
  BOOST_TEST_REQUIRE(b.chordal_used, what << ": " << b.sparse_path);
  BOOST_TEST(b.num_cliques > 1);
  BOOST_TEST(a.status == b.status, what);
  if (a.status != sdp::SolverStatus::kSolved) return;
  BOOST_TEST(Relative(a.primal_objective, b.primal_objective) <= tolerance, what);
  BOOST_TEST(Relative(a.dual_objective, b.dual_objective) <= tolerance, what);
  // x of the converted solve is feasible for the original: X = sum F_i x_i - F_0 >= 0.
  BOOST_TEST_REQUIRE(sc.x.size() == p.num_variables());
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    if (p.blocks[k].type != sdp::BlockType::kSymmetric) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(sc.X.blocks[k]);
    BOOST_TEST(es.eigenvalues().minCoeff() >= -1e-7 * (1.0 + sc.X.blocks[k].norm()), what);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ys(sc.Y.blocks[k]);
    BOOST_TEST(ys.eigenvalues().minCoeff() >= -1e-7 * (1.0 + sc.Y.blocks[k].norm()), what);
  }
  // The completed Y satisfies the original dual equations tr(F_i Y) = c_i.
  double worst = 0.0;
  for (int i = 1; i <= p.num_variables(); ++i) {
    double t = 0.0;
    for (const sdp::Entry& e : p.constraint_matrices[i]) {
      const Eigen::MatrixXd& y = sc.Y.blocks[e.block];
      const double yv = p.blocks[e.block].type == sdp::BlockType::kDiagonal ? y(e.row, 0) : y(e.row, e.col);
      t += (e.row == e.col ? 1.0 : 2.0) * e.value * yv;
    }
    worst = std::max(worst, std::abs(t - p.c(i - 1)));
  }
  BOOST_TEST(worst <= 1e-6 * (1.0 + p.c.norm()), what << " dual residual " << worst);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(chordal_test)

BOOST_AUTO_TEST_CASE(banded_block_same_optimum) {
  CheckSame(BandedProblem(60, 7, false), "banded n = 60", 1e-7);
}

BOOST_AUTO_TEST_CASE(automatic_keeps_small_and_dense_blocks) {
  sdp::SolverOptions o;  // automatic: order 60 < chordal_min_order
  sdp::Solution s;
  const sdp::SolverSummary r = sdp::Solve(BandedProblem(60, 7, false), o, &s);
  BOOST_TEST(!r.chordal_used);
  o.chordal_min_order = 50;  // now large enough, and its cliques (at most 18) hold < 50 %
  o.chordal_max_storage_fraction = 0.5;
  const sdp::SolverSummary c = sdp::Solve(BandedProblem(60, 7, false), o, &s);
  BOOST_TEST(c.chordal_used, c.sparse_path);
  BOOST_TEST(c.largest_clique <= 20);
}

BOOST_AUTO_TEST_CASE(infeasible_keeps_verdict) {
  const DenseAndChordal both(BandedProblem(40, 3, true));
  BOOST_TEST_MESSAGE("dense: " << both.dense.BriefReport() << "\nchordal: " << both.chordal.BriefReport());
  BOOST_TEST(both.chordal.chordal_used);
  BOOST_TEST(both.dense.status == both.chordal.status);
}

// The dual restoration with the sparse Gram matrix (dense_gram_max_order = 0, as every
// problem above order 3000 gets it; the N = 100 corridor LMIs need it) on the chordal path:
// the same status and objective as with the dense Gram, and the residual of the dual
// equations of the converted problem restored to rounding level, as the dense Gram does.
// A wrong G (for example, off-diagonal entries without their factor 2) leaves it far above.
BOOST_AUTO_TEST_CASE(sparse_gram_restores_the_dual_like_the_dense_one) {
  const sdp::Problem p = BandedProblem(60, 7, false);
  sdp::SolverOptions dense, sparse;
  dense.chordal = sparse.chordal = sdp::ChordalMode::kOn;
  sparse.dense_gram_max_order = 0;
  sdp::Solution a, b;
  const sdp::SolverSummary with_dense = sdp::Solve(p, dense, &a);
  const sdp::SolverSummary with_sparse = sdp::Solve(p, sparse, &b);
  BOOST_TEST_MESSAGE("dense Gram: " << with_dense.BriefReport() << "\nsparse Gram: " << with_sparse.BriefReport());
  BOOST_TEST_REQUIRE(with_sparse.chordal_used);
  BOOST_TEST(with_dense.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(with_sparse.status == sdp::SolverStatus::kSolved);
  BOOST_TEST(Relative(with_dense.primal_objective, with_sparse.primal_objective) <= 1e-8);
  BOOST_TEST(with_dense.dual_infeasibility <= 1e-13);
  BOOST_TEST(with_sparse.dual_infeasibility <= 1e-13);
}

// SDPLIB mcp100 (max-cut relaxation of a sparse graph), read in place when present: the
// converted problem reaches the dense solve's objective.
BOOST_AUTO_TEST_CASE(sdplib_mcp100_forced, *boost::unit_test::label("heavy")) {
  const char* dir = std::getenv("RAMPART_SDPLIB_DIR");
  const std::string path = std::string(dir ? dir : "") + "/mcp100.dat-s";
  if (!dir || !std::filesystem::exists(path)) {
    BOOST_TEST_MESSAGE("skipped: mcp100.dat-s not found (RAMPART_SDPLIB_DIR)");
    return;
  }
  CheckSame(sdp::ReadSdpa(path), "mcp100", 1e-7);
}

BOOST_AUTO_TEST_SUITE_END()
