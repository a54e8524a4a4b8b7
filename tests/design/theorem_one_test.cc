// Each formulation of Theorem 1 on a small network (N = 3, one on-ramp and one
// off-ramp at section 2, n = 5): answers known by hand (docs/paper-notes.md sections 2 and 3)
// or cross-checked with csdp on the same exported problem (skipped when absent).
#include <cmath>
#include <string>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>

#include "rampart/design/context.h"
#include "rampart/design/design.h"
#include "design/small_network.h"
#include "rampart/design/witness.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
using Eigen::MatrixXd;

namespace {

using rampart::testing::SmallInputs;
using rampart::testing::SmallNetwork;

using Setup = rampart::testing::SmallNetworkSetup;

rd::ObserverProblem Problem(const Setup& s, const std::string& region, const std::vector<int>& measured,
                            rd::ProblemInfo* info = nullptr) {
  const rm::Region r = rd::MakeRegion(region, s.model, s.inputs);
  rd::ProblemOptions o;
  o.lipschitz_samples = 200;
  return rd::MakeObserverProblem(s.model, s.inputs, rd::SensorMatrix(5, measured), r, o, info);
}

rd::DesignSummary Solve(const rd::ObserverProblem& d, rd::Formulation f, const std::string& backend,
                        rd::GainFile* g = nullptr) {
  rd::DesignOptions o;
  o.formulation = f;
  o.backend.name = backend;
  return rd::SolveTheoremOne(d, o, g);
}

/// Runs with our solver and, when installed, with csdp; checks that both agree.
void CrossCheck(const rd::ObserverProblem& d, rd::Formulation f, rd::DesignStatus expected,
                const std::string& what) {
  const rd::DesignSummary ours = Solve(d, f, "rampart");
  BOOST_CHECK_MESSAGE(ours.status == expected, what << " (rampart): " << ours.FullReport());
  if (!rd::CsdpAvailable()) {
    BOOST_TEST_MESSAGE("csdp is not installed: skipping the csdp cross-check of " << what);
    return;
  }
  const rd::DesignSummary theirs = Solve(d, f, "csdp");
  if (expected == rd::DesignStatus::kInfeasible) {
    // CSDP 6.2 sometimes stops with code 5/6 ("stuck at the edge of feasibility") on
    // infeasible LMIs instead of returning its ray; it must not report a solution.
    BOOST_CHECK_MESSAGE(!theirs.is_certified() && theirs.status != rd::DesignStatus::kRecheckFailed,
                        what << " (csdp): " << theirs.FullReport());
    BOOST_TEST_MESSAGE(what << " (csdp): " << theirs.BriefReport());
  } else {
    BOOST_CHECK_MESSAGE(theirs.status == expected, what << " (csdp): " << theirs.FullReport());
  }
  if (ours.is_certified() && theirs.is_certified())
    BOOST_CHECK_MESSAGE(std::abs(ours.mu - theirs.mu) <= 1e-4 * theirs.mu,
                        what << ": mu rampart " << ours.mu << " vs csdp " << theirs.mu);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(theorem_one_test)

// docs/paper-notes.md section 3: with A = I and an unmeasured state, (A - LC) e_j = e_j for every L
// and LMI 1 (derived or printed) is infeasible. Section 2 of network unmeasured here.
BOOST_AUTO_TEST_CASE(identity_a_with_unmeasured_state_is_infeasible) {
  const Setup s;
  const std::vector<int> measured = {0, 2, 3, 4};  // s1, s3, on1, off1; s2 unmeasured
  const rd::ObserverProblem d = Problem(s, "full", measured);
  CrossCheck(d, rd::Formulation::kDerived, rd::DesignStatus::kInfeasible, "derived, A = I, s2 unmeasured");
  CrossCheck(d, rd::Formulation::kPrinted, rd::DesignStatus::kInfeasible, "printed, A = I, s2 unmeasured");
  const rd::UndetectableMode m = rd::FindUndetectableMode(d.A, d.C, 0.05, s.net);
  BOOST_REQUIRE(m.found);
  BOOST_CHECK_EQUAL(m.unmeasured_states.size(), 1u);
  BOOST_CHECK_EQUAL(m.support.size(), 1u);
  BOOST_CHECK_EQUAL(m.support[0], 1);
}

BOOST_AUTO_TEST_CASE(derived_and_printed_with_every_state_measured) {
  const Setup s;
  rd::ProblemInfo info;
  const rd::ObserverProblem d = Problem(s, "full", {0, 1, 2, 3, 4}, &info);
  BOOST_CHECK(info.gamma_certified);
  BOOST_CHECK_GE(info.gamma_upper_bound, info.gamma_lower_bound);
  BOOST_CHECK_GT(info.gamma_lower_bound, 0.0);
  CrossCheck(d, rd::Formulation::kDerived, rd::DesignStatus::kCertified, "derived, C = I");
  // The printed LMI needs P - eps I <= 0 next to (alpha - 1) P + eps gamma^2 I <= 0 ... only
  // the solvers can say; both must agree.
  const rd::DesignSummary printed = Solve(d, rd::Formulation::kPrinted, "rampart");
  CrossCheck(d, rd::Formulation::kPrinted, printed.status, "printed, C = I");
}

// In the uncongested region every min keeps its free-flow branch: f is affine, no
// multiplier is left (F = 0) and a_eff = I + J_free, whose spectral radius is
// 1 - v_f T / l = 0.856 < 1: certified even with one sensor.
BOOST_AUTO_TEST_CASE(multiplier_uncongested_is_linear_and_certified) {
  const Setup s;
  const rd::ObserverProblem d = Problem(s, "uncongested", {2});
  BOOST_CHECK_EQUAL(d.structure.num_free(), 0);
  // Every state's free-flow outflow is v_f x_j, so the diagonal of a_eff is 1 - v_f T / l and
  // the coupling is one-directional (downstream): a_eff^k -> 0.
  for (int j = 0; j < 5; ++j)
    BOOST_CHECK_SMALL(d.structure.a_eff(j, j) - (1.0 - s.net.fd.free_flow_speed / 200.0), 1e-12);
  MatrixXd power = MatrixXd::Identity(5, 5);
  for (int k = 0; k < 200; ++k) power = power * d.structure.a_eff;
  BOOST_CHECK_LT(power.norm(), 1e-6);
  CrossCheck(d, rd::Formulation::kMultiplier, rd::DesignStatus::kCertified, "multiplier, uncongested, s3 only");
}

// On the full box a queue tail in an unmeasured section decouples (docs/paper-notes.md section 3):
// infeasible for the multiplier formulation, and the witness names that section.
BOOST_AUTO_TEST_CASE(multiplier_full_box_is_refuted_with_a_witness) {
  const Setup s;
  const std::vector<int> measured = {0, 2, 3, 4};
  const rd::ObserverProblem d = Problem(s, "full", measured);
  BOOST_CHECK_GT(d.structure.num_free(), 5);
  CrossCheck(d, rd::Formulation::kMultiplier, rd::DesignStatus::kInfeasible, "multiplier, full, s2 unmeasured");
  const rm::Region r = rd::MakeRegion("full", s.model, s.inputs);
  const auto w = rd::FindDecouplingWitnesses(s.model, s.inputs, r, {1});
  BOOST_REQUIRE_EQUAL(w.size(), 1u);
  BOOST_CHECK_EQUAL(w[0].state, 1);
  // The witness is real: column 2 of the Jacobian of F = x + f at its state is e_2.
  const MatrixXd J = s.model.Jacobian(w[0].x, s.inputs) + MatrixXd::Identity(5, 5);
  BOOST_CHECK_SMALL((J.col(1) - Eigen::VectorXd::Unit(5, 1)).norm(), 1e-14);
}

// docs/paper-notes.md section 2 ("Scale"): mu does not depend on the fixed mu0; the subproblem at any
// mu0 gives the normalised problem's mu (to solver accuracy, 1e-4 relative).
BOOST_AUTO_TEST_CASE(mu_is_flat_in_mu0) {
  const Setup s;
  const rd::ObserverProblem d = Problem(s, "uncongested", {2});
  rd::DesignOptions o;
  o.formulation = rd::Formulation::kMultiplier;
  const rd::DesignSummary normalised = rd::SolveTheoremOne(d, o, nullptr);
  BOOST_REQUIRE(normalised.is_certified());
  for (double mu0 : {0.1, 10.0}) {
    const rd::DesignSummary fixed = rd::SolveFixedMu0(d, o, mu0);
    BOOST_REQUIRE_MESSAGE(fixed.is_certified(), fixed.FullReport());
    BOOST_CHECK_CLOSE(fixed.mu, normalised.mu, 1e-2);
  }
}

BOOST_AUTO_TEST_SUITE_END()
