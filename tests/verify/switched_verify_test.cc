// Verification of switched certificates (docs/verification.md, "Switched certificates"):
// a designed certificate (uncongested decay, full-box growth) on the N = 3 network has no
// violation and, with the projected observer, covers every step; the same file with the
// decay claimed on the full box (a wrong rate for the regimes that occurred) is refuted.
#include <boost/test/unit_test.hpp>

#include "rampart/design/certify.h"
#include "rampart/model/scenario.h"
#include "design/three_cells_scenario.h"
#include "rampart/verify/linf_check.h"

namespace {

using namespace rampart;


struct Fixture {
  design::DesignContext context =
      design::MakeDesignContext(model::ParseScenario(testing::ThreeCellsScenarioJson(), "switched_verify_test"));
  design::DesignOutcome outcome;
  Fixture() {
    design::DesignRequest r;
    r.region = "uncongested";
    r.design.formulation = design::Formulation::kMultiplier;
    r.switched = true;
    r.classes = {"full"};
    r.find_witnesses = false;
    outcome = design::RunDesign(context, r);
  }
};

const Fixture& Designed() {
  static const Fixture f;
  return f;
}

verify::VerifyOptions Options() {
  verify::VerifyOptions o;
  o.runs = 24;
  o.steps = 600;
  o.seed = 5;
  o.threads = 2;
  o.input_mode = verify::InputMode::kUniform;  // exit capacities down to 0: queues
  o.observer_projection = verify::ObserverProjection::kPhysicalBox;
  return o;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(switched_verify_test)

BOOST_AUTO_TEST_CASE(certified_switched_gain_has_no_violation_and_full_coverage) {
  const Fixture& f = Designed();
  BOOST_REQUIRE_MESSAGE(f.outcome.summary.is_certified(), f.outcome.summary.FullReport());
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

BOOST_AUTO_TEST_SUITE_END()
