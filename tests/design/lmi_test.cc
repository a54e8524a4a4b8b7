// The LMI layer: a discrete Lyapunov inequality compiles to the matrices written out
// by hand, and solves to the analytic Lyapunov solution.
#include <cmath>
#include <map>
#include <tuple>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>

#include "rampart/design/lmi.h"
#include "rampart/design/sdp_backend.h"

namespace rd = rampart::design;
using Eigen::MatrixXd;

namespace {

// A = [0.5 0.2; 0 0.8]: Schur stable. The LMI  A' P A - P + I <= 0  with min tr(P) has
// the optimum P* solving A' P A - P = -I (any feasible P satisfies P >= P* by summing the
// Lyapunov series), i.e. vec(P*) = (I - A' (x) A')^-1 vec(I).
MatrixXd TestA() {
  MatrixXd a(2, 2);
  a << 0.5, 0.2, 0.0, 0.8;
  return a;
}

MatrixXd LyapunovSolution(const MatrixXd& a) {
  const int n = static_cast<int>(a.rows());
  MatrixXd k = MatrixXd::Identity(n * n, n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) k.block(i * n, j * n, n, n) -= a(j, i) * a.transpose();
  const MatrixXd identity = MatrixXd::Identity(n, n);
  Eigen::VectorXd vec_i = Eigen::Map<const Eigen::VectorXd>(identity.data(), n * n);
  Eigen::VectorXd p = k.fullPivLu().solve(vec_i);
  return Eigen::Map<MatrixXd>(p.data(), n, n);
}

struct Lyapunov {
  rd::LmiProgram program;
  rd::Variable P;
};

Lyapunov Build() {
  Lyapunov l;
  const MatrixXd A = TestA(), At = A.transpose();
  l.P = l.program.AddSymmetric("P", 2);
  rd::BlockLmi lmi("lyapunov", {2});
  lmi.Set(0, 0, At * l.P * A - l.P + rd::AffineExpr::Identity(2));
  l.program.AddLmi(lmi);
  l.program.AddTraceObjective(l.P, MatrixXd::Identity(2, 2));
  return l;
}

/// Dense F_k of block 0 from the compiled entries.
MatrixXd Dense(const rampart::sdp::Problem& p, int k) {
  MatrixXd m = MatrixXd::Zero(2, 2);
  for (const auto& e : p.constraint_matrices[k]) {
    BOOST_REQUIRE_EQUAL(e.block, 0);
    BOOST_REQUIRE_LE(e.row, e.col);
    m(e.row, e.col) += e.value;
    if (e.row != e.col) m(e.col, e.row) += e.value;
  }
  return m;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(lmi_test)

BOOST_AUTO_TEST_CASE(lyapunov_compiles_to_expected_matrices) {
  const Lyapunov l = Build();
  const rd::CompiledLmiProgram c = l.program.Compile();
  const rampart::sdp::Problem& p = c.problem;
  std::string error;
  BOOST_REQUIRE_MESSAGE(p.IsValid(&error), error);
  BOOST_REQUIRE_EQUAL(p.num_variables(), 3);  // P11, P12, P22 (upper triangle, column-major)
  BOOST_REQUIRE_EQUAL(p.blocks.size(), 1u);
  BOOST_CHECK_EQUAL(p.blocks[0].size, 2);
  // c = gradient of tr(P) in (P11, P12, P22).
  BOOST_CHECK_EQUAL(p.c(0), 1.0);
  BOOST_CHECK_EQUAL(p.c(1), 0.0);
  BOOST_CHECK_EQUAL(p.c(2), 1.0);
  // By hand: G(P) = A' P A - P + I, so G_0 = I and G_k = A' E_k A - E_k with
  // E_1 = e1 e1', E_2 = e1 e2' + e2 e1', E_3 = e2 e2'; SDPA: F_0 = G_0, F_k = -G_k.
  const MatrixXd A = TestA();
  MatrixXd E[3];
  E[0] = MatrixXd::Zero(2, 2);
  E[0](0, 0) = 1;
  E[1] = MatrixXd::Zero(2, 2);
  E[1](0, 1) = E[1](1, 0) = 1;
  E[2] = MatrixXd::Zero(2, 2);
  E[2](1, 1) = 1;
  BOOST_CHECK((Dense(p, 0) - MatrixXd::Identity(2, 2)).norm() < 1e-15);
  for (int k = 0; k < 3; ++k) {
    const MatrixXd expected = -(A.transpose() * E[k] * A - E[k]);
    BOOST_CHECK_MESSAGE((Dense(p, k + 1) - expected).norm() < 1e-15,
                        "F_" << k + 1 << " =\n" << Dense(p, k + 1) << "\nexpected\n" << expected);
  }
  // Only nonzeros are emitted: E_1 gives A'E_1A - E_1 = [-0.75 0.1; 0.1 0.04], three entries.
  for (const auto& entries : p.constraint_matrices)
    for (const auto& e : entries) BOOST_CHECK(e.value != 0.0);
  BOOST_CHECK_EQUAL(p.constraint_matrices[1].size(), 3u);
  // LmiValue reproduces G at a point.
  Eigen::VectorXd x(3);
  x << 2.0, 0.3, 1.5;
  MatrixXd P(2, 2);
  P << 2.0, 0.3, 0.3, 1.5;
  BOOST_CHECK((c.LmiValue(0, x) - (A.transpose() * P * A - P + MatrixXd::Identity(2, 2))).norm() < 1e-14);
  BOOST_CHECK((c.Value(l.P, x) - P).norm() == 0.0);
}

BOOST_AUTO_TEST_CASE(transpose_and_fill_of_off_diagonal_blocks) {
  // [ -I   * ; M P  -I ] with M = [1 2; 3 4]: the (0,1) block must be (M P)' = P M'.
  rd::LmiProgram prog;
  const rd::Variable P = prog.AddSymmetric("P", 2);
  MatrixXd M(2, 2);
  M << 1, 2, 3, 4;
  rd::BlockLmi lmi("fill", {2, 2});
  lmi.Set(0, 0, rd::AffineExpr::Identity(2, -1.0));
  lmi.Set(1, 0, M * P);
  lmi.Set(1, 1, rd::AffineExpr::Identity(2, -1.0));
  prog.AddLmi(lmi);
  const rd::CompiledLmiProgram c = prog.Compile();
  Eigen::VectorXd x(3);
  x << 1.0, -0.5, 2.0;
  MatrixXd Pv(2, 2);
  Pv << 1.0, -0.5, -0.5, 2.0;
  MatrixXd expected(4, 4);
  expected << -MatrixXd::Identity(2, 2), (M * Pv).transpose(), M * Pv, -MatrixXd::Identity(2, 2);
  BOOST_CHECK((c.LmiValue(0, x) - expected).norm() < 1e-14);
}

BOOST_AUTO_TEST_CASE(nonsymmetric_diagonal_block_is_rejected) {
  rd::LmiProgram prog;
  const rd::Variable Y = prog.AddFull("Y", 2, 2);
  rd::BlockLmi lmi("bad", {2});
  lmi.Set(0, 0, rd::AffineExpr(Y));  // Y is not symmetric
  prog.AddLmi(lmi);
  BOOST_CHECK_THROW(prog.Compile(), std::logic_error);
}

BOOST_AUTO_TEST_CASE(lyapunov_solves_to_analytic_answer) {
  const Lyapunov l = Build();
  const rd::CompiledLmiProgram c = l.program.Compile();
  const MatrixXd expected = LyapunovSolution(TestA());
  // Reference: P* from the Kronecker formula; tolerance 1e-6 relative (solver tolerance 1e-8).
  for (const std::string backend : {"rampart", "csdp"}) {
    if (backend == "csdp" && !rd::CsdpAvailable()) {
      BOOST_TEST_MESSAGE("csdp is not installed: skipping the csdp cross-check");
      continue;
    }
    rd::BackendOptions o;
    o.name = backend;
    auto solver = rd::SdpBackend::Create(o);
    rampart::sdp::Solution sol;
    const rampart::sdp::SolverSummary s = solver->Solve(c.problem, &sol);
    BOOST_REQUIRE_MESSAGE(s.status == rampart::sdp::SolverStatus::kSolved, backend << ": " << s.message);
    const MatrixXd P = c.Value(l.P, sol.x);
    BOOST_CHECK_MESSAGE((P - expected).norm() <= 1e-6 * expected.norm(),
                        backend << ": P =\n" << P << "\nexpected\n" << expected);
    BOOST_CHECK_CLOSE(s.primal_objective, expected.trace(), 1e-4);
  }
}

BOOST_AUTO_TEST_SUITE_END()
