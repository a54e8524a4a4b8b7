// Lipschitz bracketing (docs/verification.md, "Lipschitz constants").
#include <boost/test/unit_test.hpp>

#include "rampart/model/actm.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/lipschitz.h"

namespace {
using namespace rampart;

model::StepInputs NominalOf(const model::ActmModel& m, const model::Scenario* s = nullptr) {
  model::StepInputs in;
  in.u = Eigen::VectorXd::Constant(m.num_inputs(), 0.3);
  in.beta = s ? s->split_ratio : Eigen::VectorXd::Constant(m.network().NumOffRamps(), 0.1);
  in.xi = s ? s->xi
            : Eigen::VectorXd::Constant(m.network().NumOnRamps(), m.network().fd.congestion_wave_speed / 2);
  return in;
}

/// The paper's case study at its nominal inputs.
struct PaperCase {
  const model::Scenario sc = model::DefaultScenario();
  const model::ActmModel m{sc.network};
  const model::StepInputs in = NominalOf(m, &sc);
};
}  // namespace

BOOST_AUTO_TEST_SUITE(lipschitz_test)

BOOST_AUTO_TEST_CASE(single_section_in_free_flow_is_exact) {
  // N = 1, no ramps, uncongested region: f(x) = (T / l)(f_in - v_f rho), so the
  // Lipschitz constant is v_f T / l = 28.8889 / 200 = 0.1444445 exactly.
  model::Network net;
  net.num_sections = 1;
  const model::ActmModel m(net);
  const model::StepInputs in = NominalOf(m);
  const verify::LipschitzOptions o{.samples = 500, .local_starts = 2, .local_max_evaluations = 200};
  const verify::LipschitzSummary s = verify::EstimateLipschitz(m, m.UncongestedRegion(in), in, o);
  BOOST_TEST_MESSAGE(s.FullReport(0.2));
  const double exact = 28.8889 / 200.0;
  BOOST_CHECK_CLOSE(s.lower_bound, exact, 1e-6);
  BOOST_CHECK_GE(s.upper_bound, exact);
  BOOST_CHECK_CLOSE(s.upper_bound, exact, 1e-8);
  BOOST_CHECK(s.Verdict(0.2) == verify::LipschitzVerdict::kCertified);
  BOOST_CHECK(s.Verdict(0.1) == verify::LipschitzVerdict::kUnsound);
}

BOOST_FIXTURE_TEST_CASE(paper_case_full_box_brackets_and_refutes_gamma_half, PaperCase) {
  // docs/paper-notes.md section 3: sampling |df/dx|_2 over the full box with xi = w_c / 2 gives
  // about 0.59, so the paper's gamma = 0.5 is not a Lipschitz constant there.
  const verify::LipschitzOptions o{.samples = 3000, .local_starts = 3, .local_max_evaluations = 1500};
  const verify::LipschitzSummary s = verify::EstimateLipschitz(m, m.FullRegion(), in, o);
  BOOST_TEST_MESSAGE(s.FullReport(0.5));
  BOOST_CHECK_LE(s.lower_bound, s.upper_bound);
  BOOST_CHECK_GT(s.lower_bound, 0.5);
  BOOST_CHECK(s.Verdict(0.5) == verify::LipschitzVerdict::kUnsound);
  BOOST_CHECK(s.Verdict(s.upper_bound) == verify::LipschitzVerdict::kCertified);
  BOOST_CHECK(s.Verdict(0.5 * (s.lower_bound + s.upper_bound)) == verify::LipschitzVerdict::kUnproven ||
              s.lower_bound == s.upper_bound);
  // The witness is a real pair: recompute its quotient.
  model::StepInputs w = in;
  w.u = s.witness_u;
  Eigen::VectorXd fx(m.num_states()), fy(m.num_states());
  m.EvaluateF(s.witness_x, w, fx);
  m.EvaluateF(s.witness_y, w, fy);
  BOOST_CHECK_CLOSE((fx - fy).norm() / (s.witness_x - s.witness_y).norm(), s.lower_bound, 1e-9);
  BOOST_CHECK(m.InRegion(m.FullRegion(), s.witness_x, w));
  BOOST_CHECK(m.InRegion(m.FullRegion(), s.witness_y, w));
}

BOOST_FIXTURE_TEST_CASE(same_seed_same_bracket, PaperCase) {
  const verify::LipschitzOptions o{.samples = 300, .local_starts = 1, .local_max_evaluations = 100};
  const auto a = verify::EstimateLipschitz(m, m.FullRegion(), in, o);
  const auto b = verify::EstimateLipschitz(m, m.FullRegion(), in, o);
  BOOST_CHECK_EQUAL(a.lower_bound, b.lower_bound);
  BOOST_CHECK_EQUAL(a.upper_bound, b.upper_bound);
}

BOOST_AUTO_TEST_SUITE_END()
