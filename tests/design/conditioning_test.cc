// Badly scaled subproblems of the search (docs/lmi-derivations.md, "Conditioning"): on
// the N = 3 network every (alpha, mu0) with alpha in [0.005, 0.999] and mu0 in [1e-3, 1e3]
// must end certified (the independent recheck at the scale mu0 holds) or refuted with a
// ray that checks out on its own; mu must not depend on mu0 (docs/paper-notes.md section 2: mu0
// only sets the scale of P). Also: the equilibration keeps the solutions of an SDP.
#include <cmath>
#include <string>
#include <vector>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>

#include "rampart/design/design.h"
#include "rampart/design/sdp_backend.h"
#include "design/small_network.h"

namespace rd = rampart::design;
namespace rm = rampart::model;

BOOST_AUTO_TEST_SUITE(conditioning_test)

namespace {

rd::ObserverProblem SmallProblem(const std::string& region_name) {
  const rm::Network net = rampart::testing::SmallNetwork();
  const rm::ActmModel model(net);
  const rm::StepInputs in = rampart::testing::SmallInputs(net);
  const rm::Region region = rd::MakeRegion(region_name, model, in);
  rd::ProblemOptions po;
  po.lipschitz_samples = 0;
  // One sensor, on section 3 (state 3, 1-based): the layout of search_test.
  return rd::MakeObserverProblem(model, in, rd::SensorMatrix(5, {2}), region, po, nullptr);
}

}  // namespace

BOOST_AUTO_TEST_CASE(badly_scaled_points_are_certified_or_refuted_and_mu_is_flat_in_mu0) {
  struct Case {
    std::string region;
    rd::Formulation formulation;
  };
  // Uncongested/multiplier: certifiable for small alpha, infeasible for large alpha
  // (one sensor cannot make V vanish in one step). Full/multiplier and full/derived:
  // refuted for every alpha (witnesses in the full box; A = I for derived).
  const std::vector<Case> cases = {{"uncongested", rd::Formulation::kMultiplier},
                                   {"full", rd::Formulation::kMultiplier},
                                   {"full", rd::Formulation::kDerived}};
  const std::vector<double> alphas = {0.005, 0.01, 0.3, 0.999};
  const std::vector<double> mu0s = {1e-3, 1.0, 1e3};
  int certified = 0, refuted = 0;
  for (const Case& c : cases) {
    const rd::ObserverProblem d = SmallProblem(c.region);
    for (double alpha : alphas) {
      double mu_ref = -1.0;
      for (double mu0 : mu0s) {
        rd::DesignOptions o;
        o.formulation = c.formulation;
        o.alpha = alpha;
        const rd::DesignSummary s = rd::SolveFixedMu0(d, o, mu0);
        const std::string what = c.region + "/" + rd::ToString(c.formulation) + " alpha " + std::to_string(alpha) +
                                 " mu0 " + std::to_string(mu0) + ": " + s.FullReport();
        BOOST_CHECK_MESSAGE(s.status == rd::DesignStatus::kCertified || s.status == rd::DesignStatus::kInfeasible,
                            what);
        if (s.status == rd::DesignStatus::kInfeasible) {
          BOOST_CHECK_MESSAGE(s.ray.holds, what);
          BOOST_CHECK_MESSAGE(s.ray.max_constraint_residual <= 1e-6, what);
          ++refuted;
        }
        if (s.status == rd::DesignStatus::kCertified) {
          ++certified;
          BOOST_CHECK_MESSAGE(s.certificate.holds, what);
          if (mu_ref < 0.0) {
            mu_ref = s.mu;
          } else {
            // mu0 only sets the scale: the same mu to 1e-9 relative (the normalised
            // problem is solved to a relative gap of 1e-8 on mu^2).
            BOOST_CHECK_MESSAGE(std::abs(s.mu - mu_ref) <= 1e-9 * mu_ref, what << " mu_ref " << mu_ref);
          }
        }
      }
    }
  }
  // The uncongested multiplier problem is certified at alpha = 0.005 and 0.01 (3 mu0
  // each) and refuted at 0.3 and 0.999; both full-box problems are refuted everywhere.
  BOOST_CHECK_EQUAL(certified, 6);
  BOOST_CHECK_EQUAL(refuted, 30);
}

BOOST_AUTO_TEST_CASE(certified_scale_follows_mu0) {
  // At fixed alpha the stored P scales like mu0 (P = t P', t = mu0 / mu0') and mu1 like
  // 1 / mu0, exactly by construction; the recheck is done at each scale on its own.
  const rd::ObserverProblem d = SmallProblem("uncongested");
  rd::DesignOptions o;
  o.formulation = rd::Formulation::kMultiplier;
  o.alpha = 0.01;
  const rd::DesignSummary lo = rd::SolveFixedMu0(d, o, 1e-3);
  const rd::DesignSummary hi = rd::SolveFixedMu0(d, o, 1e3);
  BOOST_REQUIRE(lo.is_certified() && hi.is_certified());
  BOOST_CHECK_CLOSE(hi.certificate.p_min_eigenvalue / lo.certificate.p_min_eigenvalue, 1e6, 1e-8);
}

BOOST_AUTO_TEST_CASE(direct_fixed_mu0_program_is_weakly_infeasible_for_an_infeasible_alpha) {
  // The compiled fixed-mu0 program at an infeasible alpha has no ray (P -> 0, mu1 -> inf
  // approaches feasibility), so a solver can only stall there; the normalised problem
  // has one. This documents why SolveFixedMu0 solves the rescaled normalised problem.
  const rd::ObserverProblem d = SmallProblem("uncongested");
  rd::DesignOptions o;
  o.formulation = rd::Formulation::kMultiplier;
  o.alpha = 0.999;
  const rd::DesignSummary rescaled = rd::SolveFixedMu0(d, o, 1.0);
  BOOST_CHECK_MESSAGE(rescaled.status == rd::DesignStatus::kInfeasible && rescaled.ray.holds, rescaled.FullReport());
  o.fixed_mu0_direct = true;
  const rd::DesignSummary direct = rd::SolveFixedMu0(d, o, 1.0);
  BOOST_CHECK_MESSAGE(!direct.is_certified(), direct.FullReport());
  BOOST_TEST_MESSAGE("direct fixed-mu0 program at alpha = 0.999: " << direct.BriefReport());
}

BOOST_AUTO_TEST_CASE(equilibration_keeps_the_solution) {
  // min x1 + x2 s.t. [[1e4 x1, 1], [1, 1e-4 x2]] >= 0, i.e. x1 x2 >= 1 with x > 0: the
  // analytic optimum is x = (1, 1), value 2, dual Y = diag(1e-4, 1e4) off-diagonal -1.
  // The solution of the equilibrated problem must map back to it.
  rampart::sdp::Problem p;
  p.blocks = {{rampart::sdp::BlockType::kSymmetric, 2}};
  p.c = Eigen::Vector2d(1.0, 1.0);
  p.constraint_matrices.resize(3);
  p.constraint_matrices[0] = {{0, 0, 1, -1.0}};  // F_0: X = F1 x1 + F2 x2 - F0 has off-diagonal 1
  p.constraint_matrices[1] = {{0, 0, 0, 1e4}};
  p.constraint_matrices[2] = {{0, 1, 1, 1e-4}};
  const rd::Equilibration e = rd::ComputeEquilibration(p);
  const rampart::sdp::Problem s = e.Apply(p);
  // Every entry of F_1, F_2 becomes 1 before the scales are rounded to powers of two;
  // d D_r D_c rounded is within 2^1.5 of its unrounded value.
  for (int i = 1; i <= 2; ++i)
    for (const rampart::sdp::Entry& t : s.constraint_matrices[i]) {
      BOOST_CHECK_GE(std::abs(t.value), 0.35);
      BOOST_CHECK_LE(std::abs(t.value), 2.83);
    }
  rd::BackendOptions o;
  auto backend = rd::SdpBackend::Create(o);  // equilibrates (the default)
  rampart::sdp::Solution sol;
  const rampart::sdp::SolverSummary summary = backend->Solve(p, &sol);
  BOOST_REQUIRE(summary.status == rampart::sdp::SolverStatus::kSolved);
  // Analytic optimum: x1 1e4 * x2 1e-4 >= 1, min x1 + x2 = 2 at x = (1, 1).
  BOOST_CHECK_CLOSE(sol.x(0), 1.0, 1e-4);
  BOOST_CHECK_CLOSE(sol.x(1), 1.0, 1e-4);
  BOOST_CHECK_CLOSE(summary.primal_objective, 2.0, 1e-4);
  // X in original coordinates: sum F_i x_i - F_0.
  BOOST_CHECK_CLOSE(sol.X.blocks[0](0, 0), 1e4 * sol.x(0), 1e-6);
  BOOST_CHECK_CLOSE(sol.X.blocks[0](0, 1), 1.0, 1e-6);
  // Y in original coordinates is dual feasible: tr(F_i Y) = c_i.
  BOOST_CHECK_CLOSE(1e4 * sol.Y.blocks[0](0, 0), 1.0, 1e-4);
  BOOST_CHECK_CLOSE(1e-4 * sol.Y.blocks[0](1, 1), 1.0, 1e-4);
}

BOOST_AUTO_TEST_SUITE_END()
