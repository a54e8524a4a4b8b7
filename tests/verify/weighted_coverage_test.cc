// The coverage check on designs with a weighted disturbance channel (docs/verification.md,
// "Coverage under the estimation protocol"; docs/lmi-derivations.md, "The run's disturbance
// in the certificate's w"): the run's process and reading errors (d, v) become the
// certificate's w as the least-norm solution of Bw w = d, Dw w = v. A weighted design
// (tune-observer's kind) runs and holds; a file with Bw, Dw doubled and its disturbance gain
// quadrupled states the same certificate, and its check gives the same bounds with |w| halved
// (the hand-checkable case); with [Bw; Dw] of deficient rank, a step whose (d, v) is outside
// its range gives no claim and is counted, one inside it (no process error) is mapped; one
// gain per channel reads the weighted channels.
#include <boost/test/unit_test.hpp>
#include <cmath>

#include "multiplier_request.h"
#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/design/noise_weights.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/coverage_check.h"
#include "three_cells_protocol.h"

namespace {

namespace design = rampart::design;
namespace model = rampart::model;
namespace verify = rampart::verify;

struct WeightedDesign {
  model::Scenario scenario =
      model::ParseScenario(rampart::testing::ThreeCellsPaperDiagramScenario().dump(), "s.json");
  design::DesignContext context = design::MakeDesignContext(scenario);
  design::DesignOutcome outcome;
  WeightedDesign() {
    design::DesignRequest request = rampart::testing::MultiplierRequest(context);
    request.problem.weights = design::NoiseWeightsFromProtocol(scenario, {});
    outcome = design::RunDesign(context, request);
  }
};

const WeightedDesign& Weighted() {
  static const WeightedDesign w;
  return w;
}

verify::CoverageOptions WeightedCoverage() {
  return {.runs = 4,
          .steps = 300,
          .seed = 3,
          .threads = 1,
          .claim_level_veh_per_km = 60.0,
          .trace_runs = {0, 3}};
}

/// The gain file with Bw = [I 0], Dw = [0 I] (the same observer, another disturbance channel).
design::GainFile WithIdentityChannel(design::GainFile g) {
  const int n = static_cast<int>(g.Bw.rows()), p = static_cast<int>(g.Dw.rows());
  g.Bw = Eigen::MatrixXd::Zero(n, n + p);
  g.Bw.leftCols(n).setIdentity();
  g.Dw = Eigen::MatrixXd::Zero(p, n + p);
  g.Dw.rightCols(p).setIdentity();
  return g;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(weighted_coverage_test)

BOOST_AUTO_TEST_CASE(weighted_design_is_checked_with_the_mapped_disturbance) {
  const WeightedDesign& d = Weighted();
  BOOST_REQUIRE_MESSAGE(d.outcome.summary.is_certified(), d.outcome.summary.message);
  const design::GainFile& g = d.outcome.gains;
  const int n = static_cast<int>(g.Bw.rows()), p = static_cast<int>(g.Dw.rows());
  BOOST_REQUIRE(g.noise_weights.present());
  BOOST_REQUIRE(!(g.Bw.leftCols(n).isIdentity(0.0)));  // a weighted channel, not [I 0]
  const verify::CoverageSummary s = verify::RunCoverageCheck(d.scenario, g, WeightedCoverage());
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_CHECK_EQUAL(s.steps, int64_t{4} * 301);
  BOOST_CHECK_EQUAL(s.violations, 0);
  BOOST_CHECK_EQUAL(s.claim_violations, 0);
  BOOST_CHECK_LE(s.worst_ratio, 1.0);
  BOOST_CHECK_EQUAL(s.out_of_range_steps, 0);  // [Bw; Dw] is square and invertible here
  BOOST_CHECK(s.disturbance_map.find("rank 9 = n + p") != std::string::npos);
  BOOST_CHECK_GT(s.class_steps[0], 0);
  // Bw = [diag(b) 0], Dw = [0 diag(c)]: w = [d ./ b; v ./ c], so |w| lies between |(d, v)| /
  // max(b, c) and |(d, v)| / min(b, c); |(d, v)| is what the identity channel's check sees.
  Eigen::VectorXd weights(n + p);
  weights << g.Bw.leftCols(n).diagonal(), g.Dw.rightCols(p).diagonal();
  const verify::CoverageSummary plain =
      verify::RunCoverageCheck(d.scenario, WithIdentityChannel(g), WeightedCoverage());
  BOOST_CHECK_EQUAL(plain.disturbance_map, "w = [d; v] (Bw = [I 0], Dw = [0 I])");
  for (size_t t = 0; t < s.traces.size(); ++t)
    for (int k = 0; k < 300; ++k) {
      const double dv = plain.traces[t].w_norm[k], w = s.traces[t].w_norm[k];
      BOOST_CHECK_LE(w, (1.0 + 1e-9) * dv / weights.minCoeff());
      BOOST_CHECK_GE(w, (1.0 - 1e-9) * dv / weights.maxCoeff());
    }
}

BOOST_AUTO_TEST_CASE(doubled_channel_with_a_quadrupled_gain_gives_the_same_bounds) {
  // Bw = [2I 0], Dw = [0 2I] and 4 mu0: the certificate V+ <= (1 - alpha) V + alpha mu0 |w|^2
  // is the same statement about (d, v) (Bw w = d gives w = [d; v] / 2), so the recursion,
  // the claims and the resets are those of the identity channel, and |w| is half of |(d, v)|.
  const WeightedDesign& d = Weighted();
  BOOST_REQUIRE(d.outcome.summary.is_certified());
  const design::GainFile plain = WithIdentityChannel(d.outcome.gains);
  design::GainFile doubled = plain;
  doubled.Bw *= 2.0;
  doubled.Dw *= 2.0;
  doubled.mu0 *= 4.0;
  const verify::CoverageSummary a = verify::RunCoverageCheck(d.scenario, plain, WeightedCoverage());
  const verify::CoverageSummary b =
      verify::RunCoverageCheck(d.scenario, doubled, WeightedCoverage());
  BOOST_TEST_MESSAGE(b.FullReport());
  BOOST_CHECK(b.disturbance_map.find("[Bw; Dw]^+") != std::string::npos);
  BOOST_CHECK_EQUAL(b.claim_steps, a.claim_steps);
  BOOST_CHECK_EQUAL(b.reset_steps, a.reset_steps);
  BOOST_CHECK_EQUAL(b.violations, a.violations);
  BOOST_CHECK_CLOSE(b.w_norm_max, 0.5 * a.w_norm_max, 1e-9);
  for (size_t t = 0; t < a.traces.size(); ++t)
    for (int k = 0; k <= 300; ++k) {
      BOOST_CHECK_CLOSE(b.traces[t].cell_bound[k], a.traces[t].cell_bound[k], 1e-9);
      if (k < 300) BOOST_CHECK_CLOSE(b.traces[t].w_norm[k], 0.5 * a.traces[t].w_norm[k], 1e-9);
    }
}

BOOST_AUTO_TEST_CASE(disturbance_outside_the_channel_range_gives_no_claim) {
  // No process channel for state 1 (row 1 of Bw zero): rank [Bw; Dw] = n + p - 1. Under the
  // protocol (process disturbance, input errors) d_1 != 0 at every step, so no w gives (d, v):
  // no bound update, the box bound at every step. In the seed paper's setting (the model's own
  // truth, true inputs) d = 0 and every step is mapped.
  const WeightedDesign& d = Weighted();
  BOOST_REQUIRE(d.outcome.summary.is_certified());
  design::GainFile g = WithIdentityChannel(d.outcome.gains);
  g.Bw.row(0).setZero();
  verify::CoverageOptions o = WeightedCoverage();
  const verify::CoverageSummary s = verify::RunCoverageCheck(d.scenario, g, o);
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_CHECK(s.disturbance_map.find("rank 8 < n + p = 9") != std::string::npos);
  BOOST_CHECK_EQUAL(s.out_of_range_steps, int64_t{4} * 300);
  BOOST_CHECK_EQUAL(s.class_steps[0], 0);
  BOOST_CHECK_EQUAL(s.reset_steps, s.steps);  // B[k] is the box bound at every step
  BOOST_CHECK_EQUAL(s.violations, 0);
  BOOST_CHECK(std::isnan(s.traces[0].w_norm[10]));
  o.paper_setting = true;
  const verify::CoverageSummary paper = verify::RunCoverageCheck(d.scenario, g, o);
  BOOST_TEST_MESSAGE(paper.FullReport());
  BOOST_CHECK_EQUAL(paper.out_of_range_steps, 0);
  BOOST_CHECK_GT(paper.class_steps[0], 0);
  BOOST_CHECK_EQUAL(paper.violations, 0);
}

BOOST_AUTO_TEST_CASE(per_channel_groups_read_the_weighted_channels) {
  // A switched design with weighted Bw = [diag(b) 0], Dw = [0 diag(c)] and one gain per
  // channel: its update sum_i lambda_i w_i^2 with w = [d ./ b; v ./ c] is the update of the
  // identity channel with lambda_i / b_i^2 (c_i^2 for the readings): the same bounds.
  const WeightedDesign& d = Weighted();
  design::DesignRequest request = rampart::testing::MultiplierRequest(d.context);
  request.problem.weights = design::NoiseWeightsFromProtocol(d.scenario, {});
  request.switched = true;
  request.find_witnesses = false;
  request.switched_options.disturbance_groups = "per-channel";
  const design::DesignOutcome out = design::RunDesign(d.context, request);
  BOOST_REQUIRE_MESSAGE(out.summary.is_certified(), out.summary.FullReport());
  const design::GainFile& g = out.gains;
  const int n = static_cast<int>(g.Bw.rows()), p = static_cast<int>(g.Dw.rows());
  const verify::CoverageSummary s = verify::RunCoverageCheck(d.scenario, g, WeightedCoverage());
  BOOST_TEST_MESSAGE(s.FullReport());
  BOOST_CHECK_EQUAL(s.disturbance_groups, "per-channel");
  BOOST_CHECK_EQUAL(s.violations, 0);
  BOOST_CHECK_EQUAL(s.out_of_range_steps, 0);
  BOOST_CHECK_GT(s.class_steps[0], 0);
  Eigen::VectorXd weights(n + p);
  weights << g.Bw.leftCols(n).diagonal(), g.Dw.rightCols(p).diagonal();
  design::GainFile plain = WithIdentityChannel(g);
  for (design::RegimeClass& c : plain.classes) c.beta_groups = c.beta_groups.cwiseQuotient(weights.cwiseAbs2());
  const verify::CoverageSummary a = verify::RunCoverageCheck(d.scenario, plain, WeightedCoverage());
  BOOST_CHECK_EQUAL(a.claim_steps, s.claim_steps);
  BOOST_CHECK_EQUAL(a.reset_steps, s.reset_steps);
  for (size_t t = 0; t < a.traces.size(); ++t)
    for (int k = 0; k <= 300; ++k) BOOST_CHECK_CLOSE(s.traces[t].cell_bound[k], a.traces[t].cell_bound[k], 1e-9);
}

BOOST_AUTO_TEST_SUITE_END()
