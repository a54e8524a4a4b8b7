// The observer's tuning rule (include/rampart/verify/observer_tuning.h): least mean training
// RMSE, ties within one standard error of the paired difference go to the grid's earlier
// candidate.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/estimation_study.h"
#include "rampart/verify/observer_tuning.h"
#include "../three_cells_protocol.h"
#include "multiplier_request.h"

namespace rv = rampart::verify;
namespace rm = rampart::model;
namespace rd = rampart::design;

BOOST_AUTO_TEST_SUITE(observer_tuning_test)

BOOST_AUTO_TEST_CASE(a_candidate_better_on_every_run_beats_the_preferred_one) {
  // B is 0.01 below A on each run: the paired difference has no spread, so A is not tied.
  const rv::ObserverSelection s = rv::SelectObserverCandidate({{0.10, 0.12, 0.11}, {0.09, 0.11, 0.10}}, {"A", "B"});
  BOOST_TEST(s.best_mean == 1);
  BOOST_TEST(s.selected == 1);
  BOOST_TEST(s.mean[0] == 0.11, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(s.spread[0] < 1e-12);
  BOOST_TEST(!s.tied[0]);
  BOOST_TEST(s.reason.find("'B'") != std::string::npos, s.reason);
}

BOOST_AUTO_TEST_CASE(a_difference_within_the_spread_keeps_the_earlier_candidate) {
  // Means 0.11 and 0.109; differences A - B = -0.005, 0.007, 0.001: standard error 0.0035 > 0.001.
  const rv::ObserverSelection s =
      rv::SelectObserverCandidate({{0.100, 0.120, 0.110}, {0.105, 0.113, 0.109}}, {"A", "B"});
  BOOST_TEST(s.best_mean == 1);
  BOOST_TEST(s.selected == 0);
  BOOST_TEST(s.tied[0]);
  BOOST_TEST(s.spread[0] == 0.006 / std::sqrt(3.0), boost::test_tools::tolerance(1e-9));  // sd 0.006, 3 runs
  BOOST_TEST(s.reason.find("within the run-to-run spread") != std::string::npos, s.reason);
  // The same scores with B listed first: B is both the best and the first tied.
  const rv::ObserverSelection swapped =
      rv::SelectObserverCandidate({{0.105, 0.113, 0.109}, {0.100, 0.120, 0.110}}, {"B", "A"});
  BOOST_TEST(swapped.selected == 0);
  BOOST_TEST(swapped.best_mean == 0);
}

BOOST_AUTO_TEST_CASE(one_run_ranks_by_its_rmse_and_says_so) {
  const rv::ObserverSelection s = rv::SelectObserverCandidate({{0.0386}, {0.0371}}, {"weighted", "unweighted"});
  BOOST_TEST(s.selected == 1);
  BOOST_TEST(s.reason.find("one training run") != std::string::npos, s.reason);
}

BOOST_AUTO_TEST_CASE(uncertified_and_diverged_candidates_are_not_eligible) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const rv::ObserverSelection s = rv::SelectObserverCandidate({{}, {0.01, nan}, {0.5, 0.6}}, {"a", "b", "c"});
  BOOST_TEST(!s.eligible[0]);
  BOOST_TEST(!s.eligible[1]);
  BOOST_TEST(s.selected == 2);
  BOOST_TEST(rv::SelectObserverCandidate({{}, {}}, {"a", "b"}).selected == -1);
  BOOST_CHECK_THROW(rv::SelectObserverCandidate({{0.1, 0.2}, {0.1}}, {"a", "b"}), std::invalid_argument);
  BOOST_CHECK_THROW(rv::SelectObserverCandidate({{0.1}}, {}), std::invalid_argument);
}

// A case whose answer is known: the demands the estimators get are 30 % off and the
// readings nearly exact, so the open loop (L = 0) drifts and the certified observer, which
// corrects with four sensors on five states, does not. Listed first (preferred), the open
// loop must still lose on the three training runs' mean.
BOOST_AUTO_TEST_CASE(the_rule_prefers_the_correcting_observer_to_a_drifting_open_loop) {
  nlohmann::json j = rampart::testing::ThreeCellsPaperDiagramScenario();
  j["steps"] = 400;
  j["estimation"]["demand_bias_relative"] = 0.3;
  j["estimation"]["measurement_noise_std_veh_per_m"] = 1e-5;
  const rm::Scenario s = rm::ParseScenario(j.dump(), "s.json");
  const rd::DesignContext context = rd::MakeDesignContext(s);
  const rd::DesignRequest request = rampart::testing::MultiplierRequest(context);
  const rm::ActmModel model(s.network);
  const rd::DesignOutcome out = rd::RunDesign(context, request);
  BOOST_TEST_REQUIRE(out.summary.is_certified(), out.summary.message);
  rm::GainFile open_loop = out.gains;
  open_loop.L.setZero();
  rv::EstimationStudyOptions o;
  o.estimators = {"observer"};
  std::vector<std::vector<double>> rmse(2);
  for (std::uint64_t seed : {11, 12, 13}) {
    const rm::ProtocolRun run = rm::SimulateProtocol(s, seed);
    const rv::SensorGeometry g = rv::GeometryOf(s, run.schedule, false);
    const Eigen::VectorXd x0 = 0.5 * s.network.CriticalDensities();
    int c = 0;
    for (const rm::GainFile* gains : {static_cast<const rm::GainFile*>(&open_loop), &out.gains}) {
      const auto r = rv::RunEstimators(model, g, {run.estimator_inputs, run.readings, run.truth.states, x0}, gains, o,
                                       nullptr, nullptr);
      rmse[c++].push_back(r.front().metrics.rmse);
    }
  }
  const rv::ObserverSelection sel = rv::SelectObserverCandidate(rmse, {"open loop", "certified observer"});
  // Known: the observer is better on every run, by more than the runs' spread.
  for (int j = 0; j < 3; ++j) BOOST_TEST(rmse[1][j] < rmse[0][j], "run " << j << ": " << rmse[1][j] << " vs " << rmse[0][j]);
  BOOST_TEST(!sel.tied[0], "open loop " << sel.mean[0] << ", observer " << sel.mean[1] << ", spread " << sel.spread[0]);
  BOOST_TEST(sel.selected == 1, sel.reason);
}

BOOST_AUTO_TEST_SUITE_END()
