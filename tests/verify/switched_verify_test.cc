// Verification of switched certificates (docs/verification.md, "Switched certificates" and
// "Coverage under the estimation protocol"): a designed certificate (uncongested decay,
// full-box growth) on the N = 3 network passes the file recheck that derives everything
// (RecheckGains), has no violation in randomized runs and covers every step with the
// projected observer; files that claim too small a bound (a decay on the full box, a rate
// or disturbance gain too small), a wrong regime sequence (the decay class's rate used where
// the queue class applies) or a tampered P are refused by the recheck, and the runs refute
// them (the checks can fail). The coverage check (claims along runs of the scenario's
// protocol, the bound reset to the physical box) holds for the certificate and refutes a
// file that claims too fast a decay; the componentwise bound (theorem C) holds along the
// runs of the plain observer and makes claims with local gains.
#include <boost/test/unit_test.hpp>

#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "rampart/design/certify.h"
#include "rampart/design/gain_recheck.h"
#include "rampart/model/scenario.h"
#include "design/three_cells_scenario.h"
#include "multiplier_request.h"
#include "rampart/verify/coverage_check.h"
#include "rampart/verify/linf_check.h"

namespace {

namespace design = rampart::design;
namespace model = rampart::model;
namespace verify = rampart::verify;

/// The N = 3 scenario with a downstream bottleneck (a queue that reaches the unmeasured
/// sections 1 and 2) in its generator, and nearly exact readings (so that the bound is not
/// dominated by the noise and a wrong rate shows).
model::Scenario QueueScenario() {
  nlohmann::json j = nlohmann::json::parse(rampart::testing::ThreeCellsScenarioJson());
  j["sensors"]["noise_variance"] = 1e-12;
  j["inputs"] = {{"generator",
                  {{"bottlenecks", {{{"start_s", 40}, {"end_s", 160}, {"downstream_capacity_veh_per_s", 0.05}}}}}}};
  return model::ParseScenario(j.dump(), "switched_verify_test");
}

struct Fixture {
  design::DesignContext context = design::MakeDesignContext(QueueScenario());
  design::DesignOutcome outcome;
  Fixture() {
    design::DesignRequest r = rampart::testing::MultiplierRequest(context);
    r.switched = true;
    r.classes = {{"full", design::MakeRegionForProfile("full", model::ActmModel(context.scenario.network), context)}};
    r.find_witnesses = false;
    outcome = design::RunDesign(context, r);
  }
};

const Fixture& Designed() {
  static const Fixture f;
  return f;
}

verify::VerifyOptions Options() {
  // Uniform inputs: exit capacities down to 0, so queues form.
  return {.runs = 24, .steps = 600, .seed = 5, .threads = 2, .input_mode = verify::InputMode::kUniform,
          .observer_projection = verify::ObserverProjection::kPhysicalBox};
}

verify::CoverageOptions Coverage() {
  return {.runs = 8, .steps = 200, .seed = 3, .threads = 2, .claim_level_veh_per_km = 60.0};
}

}  // namespace

BOOST_AUTO_TEST_SUITE(switched_verify_test)

BOOST_AUTO_TEST_CASE(switched_file_passes_the_recheck_that_derives_everything) {
  const Fixture& f = Designed();
  BOOST_REQUIRE_MESSAGE(f.outcome.summary.is_certified(), f.outcome.summary.FullReport());
  const design::GainRecheck r = design::RecheckGains(f.outcome.gains, f.context.scenario, ".");
  BOOST_CHECK_MESSAGE(r.is_certified(), r.Verdict());
  // A tampered P: refused (the stored certificate or the LMIs no longer match).
  design::GainFile g = f.outcome.gains;
  g.P(0, 1) += 0.25 * g.P(0, 0);
  g.P(1, 0) = g.P(0, 1);
  BOOST_CHECK(!design::RecheckGains(g, f.context.scenario, ".").is_certified());
  // A class rate claimed larger (a smaller bound) than certified: refused.
  design::GainFile h = f.outcome.gains;
  h.classes[1].alpha = 0.5 * (h.classes[1].alpha + 0.0);
  BOOST_CHECK(!design::RecheckGains(h, f.context.scenario, ".").is_certified());
}

BOOST_AUTO_TEST_CASE(certified_switched_gain_has_no_violation_and_full_coverage) {
  const Fixture& f = Designed();
  BOOST_REQUIRE(f.outcome.summary.is_certified());
  const model::ActmModel m(f.context.scenario.network);
  const verify::VerifySummary s = verify::RunVerification(m, f.outcome.gains, f.context.inputs, Options());
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_CHECK_EQUAL(s.violations, 0);
  // The full box contains both states at every step (true state clamped, estimate projected).
  BOOST_CHECK_EQUAL(s.uncovered_steps, 0);
  BOOST_CHECK_EQUAL(s.covered_steps, int64_t{24} * 601);
  BOOST_REQUIRE_EQUAL(s.class_steps.size(), 2u);
  BOOST_CHECK_GT(s.class_steps[0], 0);  // free flow: the decay class
  BOOST_CHECK_GT(s.class_steps[1], 0);  // queues: the growth class
  BOOST_CHECK_GT(s.cell_bound_sum, s.cell_error_sum);
  BOOST_CHECK_LE(s.worst_ratio, 1.0);
}

BOOST_AUTO_TEST_CASE(decay_claimed_in_queues_is_refuted) {
  const Fixture& f = Designed();
  BOOST_REQUIRE(f.outcome.summary.is_certified());
  design::GainFile g = f.outcome.gains;
  g.classes[1].alpha = g.classes[0].alpha;  // the regime sequence's queues claimed to decay
  g.classes[1].beta = g.classes[0].beta;
  BOOST_CHECK(!design::RecheckCertificate(g).holds);
  const model::ActmModel m(f.context.scenario.network);
  verify::VerifyOptions o = Options();
  o.bang_bang_share = 1.0;
  const verify::VerifySummary s = verify::RunVerification(m, g, f.context.inputs, o);
  BOOST_TEST_MESSAGE(s.BriefReport());
  BOOST_CHECK_GT(s.violations, 0);
  BOOST_CHECK_GT(s.worst_ratio, 1.0);
}

BOOST_AUTO_TEST_CASE(coverage_check_holds_for_the_certificate_and_refutes_too_fast_a_decay) {
  const Fixture& f = Designed();
  BOOST_REQUIRE(f.outcome.summary.is_certified());
  const verify::CoverageSummary s = verify::RunCoverageCheck(f.context.scenario, f.outcome.gains, Coverage());
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_CHECK_EQUAL(s.violations, 0);
  BOOST_CHECK_EQUAL(s.claim_violations, 0);
  BOOST_CHECK_EQUAL(s.steps, int64_t{8} * 201);
  BOOST_CHECK_LE(s.worst_ratio, 1.0);
  BOOST_CHECK_GT(s.congested_steps, 0);  // the bottleneck's queue is in the runs
  BOOST_REQUIRE_EQUAL(s.class_steps.size(), 2u);
  BOOST_CHECK_GT(s.class_steps[1], 0);
  BOOST_CHECK_EQUAL(s.no_class_steps, 0);  // the full box always applies
  // The starting bound is the physical box: a reset at step 0 of every run.
  BOOST_CHECK_GE(s.reset_steps, 8);
  // Too small a bound: every class claimed to shrink V by 90 % per step. The bound starts
  // at the physical box and then falls to the disturbance floor at once, below the actual
  // error (the check can fail).
  design::GainFile g = f.outcome.gains;
  for (design::RegimeClass& c : g.classes) c.alpha = 0.9;
  g.alpha = 0.9;
  BOOST_CHECK(!design::RecheckCertificate(g).holds);
  const verify::CoverageSummary bad = verify::RunCoverageCheck(f.context.scenario, g, Coverage());
  BOOST_TEST_MESSAGE(bad.FullReport());
  BOOST_CHECK_GT(bad.violations, 0);
  BOOST_CHECK_GT(bad.worst_ratio, 1.0);
}

BOOST_AUTO_TEST_CASE(grouped_certificate_passes_the_full_recheck_and_its_bound_holds_along_runs) {
  // docs/lmi-derivations.md, "Disturbance groups": one gain per channel of w in every class;
  // the coverage check's bound uses sum_g beta_{c,g} |w_g[k]|^2 with the run's own w.
  const Fixture& f = Designed();
  design::DesignRequest r = rampart::testing::MultiplierRequest(f.context);
  r.switched = true;
  r.classes = {{"full", design::MakeRegionForProfile("full", model::ActmModel(f.context.scenario.network), f.context)}};
  r.find_witnesses = false;
  r.switched_options.disturbance_groups = "per-channel";
  const design::DesignOutcome out = design::RunDesign(f.context, r);
  BOOST_REQUIRE_MESSAGE(out.summary.is_certified(), out.summary.FullReport());
  const design::GainRecheck check = design::RecheckGains(out.gains, f.context.scenario, ".");
  BOOST_CHECK_MESSAGE(check.is_certified(), check.Verdict());
  const verify::CoverageSummary s = verify::RunCoverageCheck(f.context.scenario, out.gains, Coverage());
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_CHECK_EQUAL(s.disturbance_groups, "per-channel");
  BOOST_CHECK_EQUAL(s.violations, 0);
  BOOST_CHECK_EQUAL(s.claim_violations, 0);
  BOOST_CHECK_LE(s.worst_ratio, 1.0);
  BOOST_CHECK_EQUAL(s.no_class_steps, 0);
  // Randomized runs (verify without --protocol) with the group gains in the recursion.
  const verify::VerifySummary runs =
      verify::RunVerification(model::ActmModel(f.context.scenario.network), out.gains, f.context.inputs, Options());
  BOOST_TEST_MESSAGE(runs.BriefReport());
  BOOST_CHECK_EQUAL(runs.violations, 0);
  BOOST_CHECK_GT(runs.covered_steps, 0);
  BOOST_CHECK_LE(runs.worst_ratio, 1.0);
  // Too fast a decay with the group gains: refused by the recheck and refuted by the runs.
  design::GainFile g = out.gains;
  for (design::RegimeClass& c : g.classes) c.alpha = 0.9;
  g.alpha = 0.9;
  BOOST_CHECK(!design::RecheckCertificate(g).holds);
  const verify::CoverageSummary bad = verify::RunCoverageCheck(f.context.scenario, g, Coverage());
  BOOST_CHECK_GT(bad.violations, 0);
}

BOOST_AUTO_TEST_CASE(componentwise_bound_holds_along_the_protocol_and_claims_below_the_box) {
  // docs/lmi-derivations.md, "Componentwise bound" (theorem C): |e_i[k]| <= b_i[k] for the
  // plain observer along every run, whatever the gain; with local gains (each sensor
  // corrects its own cell) the bound falls below the box in free flow. It fails if the
  // recursion drops a term (the identity of F = x + f, the readings' |L| |w2|, a branch).
  const Fixture& f = Designed();
  design::DesignRequest r = rampart::testing::MultiplierRequest(f.context);
  r.problem.gain_radius_cells = 0;
  r.find_witnesses = false;
  const design::DesignOutcome local = design::RunDesign(f.context, r);
  BOOST_REQUIRE_MESSAGE(local.summary.is_certified(), local.summary.FullReport());
  verify::CoverageOptions o = Coverage();
  o.projection = false;
  o.componentwise = true;
  o.trace_runs = {0};
  for (const design::GainFile* g : {&local.gains, &f.outcome.gains}) {
    const verify::CoverageSummary s = verify::RunCoverageCheck(f.context.scenario, *g, o);
    BOOST_TEST_MESSAGE(s.FullReport());
    BOOST_CHECK_EQUAL(s.componentwise.violations, 0);
    BOOST_CHECK_LE(s.componentwise.worst_ratio, 1.0 + 1e-9);
    BOOST_CHECK_GT(s.componentwise.worst_ratio, 0.0);
    BOOST_REQUIRE_EQUAL(s.traces.size(), 1u);
    BOOST_CHECK_EQUAL(s.traces[0].componentwise_bound.size(), 201);
    BOOST_CHECK(!s.has_violation());
  }
  // The local gain's bound is a claim: below the box (about 130 veh/km here) on most steps.
  const verify::CoverageSummary s = verify::RunCoverageCheck(f.context.scenario, local.gains, o);
  BOOST_CHECK_GT(s.componentwise.claim_steps, s.steps / 2);
  BOOST_CHECK_LT(s.componentwise.bound_sum / s.steps, 60.0);
  // The window's bound is the smaller of the two recursions: never above the one-step one,
  // below it for the dense gain (the product keeps the signs that |I + J - L C| drops),
  // and it holds (o.componentwise_window is 10 by default).
  verify::CoverageOptions one = o;
  one.componentwise_window = 0;
  for (const design::GainFile* g : {&local.gains, &f.outcome.gains}) {
    const verify::CoverageSummary w = verify::RunCoverageCheck(f.context.scenario, *g, o);
    const verify::CoverageSummary b = verify::RunCoverageCheck(f.context.scenario, *g, one);
    BOOST_CHECK_EQUAL(w.componentwise.violations, 0);
    BOOST_CHECK_LE(w.componentwise.bound_sum, b.componentwise.bound_sum * (1.0 + 1e-12));
    BOOST_CHECK_GE(w.componentwise.claim_steps, b.componentwise.claim_steps);
    if (g == &f.outcome.gains) BOOST_CHECK_LT(w.componentwise.bound_sum, 0.99 * b.componentwise.bound_sum);
  }
}

BOOST_AUTO_TEST_CASE(componentwise_bound_holds_for_adversarial_gains) {
  // Theorem C holds for any gain: scaled, sign-flipped, random dense, and one large enough
  // that the observer diverges (the bound then grows with the error, and the reset to the
  // box keeps it finite). Runs with bottleneck queues; windows of 1, 10 and 30 steps.
  // componentwise_bound_test.cc tries the one-step and window formulas on random networks.
  const Fixture& f = Designed();
  std::vector<std::pair<std::string, design::GainFile>> gains;
  for (const auto& [name, s] : {std::pair<const char*, double>{"3 L", 3.0}, {"-L", -1.0}, {"30 L", 30.0}}) {
    gains.emplace_back(name, f.outcome.gains);
    gains.back().second.L *= s;
  }
  gains.emplace_back("random dense", f.outcome.gains);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> entry(-0.5, 0.5);
  for (double& v : gains.back().second.L.reshaped()) v = entry(rng);
  verify::CoverageOptions o = Coverage();
  o.projection = false;
  o.componentwise = true;
  for (const int window : {1, 10, 30})
    for (const auto& [name, g] : gains) {
      o.componentwise_window = window;
      const verify::CoverageSummary s = verify::RunCoverageCheck(f.context.scenario, g, o);
      BOOST_TEST_MESSAGE(name << ", window " << window << ": worst |e_i| / b_i = " << s.componentwise.worst_ratio
                              << ", mean max_i b_i = " << s.componentwise.bound_sum / s.steps << " veh/km");
      BOOST_CHECK_EQUAL(s.componentwise.violations, 0);
      BOOST_CHECK_LE(s.componentwise.worst_ratio, 1.0 + 1e-9);
      BOOST_CHECK_GT(s.componentwise.worst_ratio, 0.0);
    }
}

BOOST_AUTO_TEST_CASE(componentwise_free_flow_radius_is_the_transport_diagonal_without_a_gain) {
  // In free flow the model's Jacobian is acyclic (errors travel downstream), so with L = 0
  // the spectral radius of |I + J| is its largest diagonal entry, 1 - v_f T / l; a local
  // gain keeps it below 1.
  const Fixture& f = Designed();
  design::GainFile open_loop = f.outcome.gains;
  open_loop.L.setZero();
  const verify::FreeFlowComponentwise none = verify::ComponentwiseInFreeFlow(f.context.scenario, open_loop);
  const model::ActmModel m(f.context.scenario.network);
  model::StepInputs in;
  in.u = Eigen::VectorXd::Zero(m.num_inputs());
  in.beta = f.context.scenario.split_ratio;
  in.xi = f.context.scenario.xi;
  const model::MinGraph graph = m.BuildMinGraph(in);
  model::Regime free_flow;
  for (const model::MinNode& node : graph.nodes) free_flow.active.push_back(node.free_flow_branch);
  const Eigen::MatrixXd j = graph.Jacobian(free_flow);
  const double diagonal = (Eigen::VectorXd::Ones(j.rows()) + j.diagonal()).cwiseAbs().maxCoeff();
  BOOST_CHECK_CLOSE(none.spectral_radius, diagonal, 1e-6);
  BOOST_CHECK_LT(none.spectral_radius, 1.0);
  BOOST_CHECK_GE(none.row_sum_max, none.spectral_radius);
}

BOOST_AUTO_TEST_CASE(coverage_options_are_checked) {
  verify::CoverageOptions o;
  std::string why;
  o.claim_level_veh_per_km = 0.0;
  BOOST_CHECK(!o.IsValid(&why));
  BOOST_CHECK(why.find("claim level") != std::string::npos);
  o = verify::CoverageOptions();
  o.trace_runs = {o.runs};
  BOOST_CHECK(!o.IsValid(&why));
  // The componentwise bound holds for the unprojected estimate only.
  o = verify::CoverageOptions();
  o.componentwise = true;
  BOOST_CHECK(!o.IsValid(&why));
  BOOST_CHECK(why.find("plain observer") != std::string::npos);
  o.projection = false;
  BOOST_CHECK(o.IsValid(&why));
}

BOOST_AUTO_TEST_SUITE_END()
