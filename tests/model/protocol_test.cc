// The estimation protocol (include/rampart/model/protocol.h): parsing, bad input, and
// what a run gives the estimators.
#include <cmath>
#include <string>

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "rampart/model/input_error.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/scenario.h"
#include "../three_cells_protocol.h"

namespace rm = rampart::model;
using json = nlohmann::json;

namespace {

// Three sections, on-ramp at 2, off-ramp at 3; sensors: section 2, on-ramp 1, off-ramp 1.
json Base() { return rampart::testing::ThreeCellsProtocolScenario(); }

std::string ErrorOf(const json& j) {
  try {
    rm::ParseScenario(j.dump(), "s.json");
  } catch (const rampart::InputError& e) {
    return e.what();
  }
  return "";
}

bool Mentions(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

BOOST_AUTO_TEST_SUITE(protocol_test)

BOOST_AUTO_TEST_CASE(parses_and_rejects_inconsistent_fields) {
  const rm::Scenario s = rm::ParseScenario(Base().dump(), "s.json");
  BOOST_TEST(s.estimation.present);
  BOOST_TEST(s.noise_variance == 1e-6, boost::test_tools::tolerance(1e-12));  // std 1e-3 -> variance 1e-6
  BOOST_TEST(rm::ScheduleOf(s).period_steps[2] == 60);
  json j = Base();
  j["estimation"]["training_seed"] = 3;  // equal to the test seed
  BOOST_TEST(Mentions(ErrorOf(j), "estimation.training_seed"));
  j = Base();
  j["estimation"]["inputs"] = "nominal";  // demand noise without measured inputs
  BOOST_TEST(Mentions(ErrorOf(j), "estimation.demand_noise_relative"));
  j = Base();
  j["estimation"]["sensor_periods_s"] = {20, 30.5, 60};  // not a multiple of T = 1 s
  BOOST_TEST(Mentions(ErrorOf(j), "estimation.sensor_periods_s[2]"));
  j = Base();
  j["estimation"]["sensor_periods_s"] = {20, 30};  // one per sensor
  BOOST_TEST(Mentions(ErrorOf(j), "estimation.sensor_periods_s"));
  j = Base();
  j["sensors"]["noise_variance"] = 1e-3;  // both readings of the noise
  BOOST_TEST(Mentions(ErrorOf(j), "sensors.noise_variance"));
  j = Base();
  j["estimation"].erase("measurement_noise_std_veh_per_m");
  BOOST_TEST(Mentions(ErrorOf(j), "measurement_noise_std_veh_per_m"));
}

BOOST_AUTO_TEST_CASE(estimators_never_see_the_true_inputs_and_readings_are_causal) {
  const rm::Scenario s = rm::ParseScenario(Base().dump(), "s.json");
  const rm::ProtocolRun run = rm::SimulateProtocol(s, s.seed);
  const int K = s.steps;
  // Measured demands differ from the truth; f_out is the nominal (no fluctuation).
  BOOST_TEST((run.estimator_inputs.u.row(0) - run.truth.inputs.u.row(0)).cwiseAbs().maxCoeff() > 1e-3);
  BOOST_TEST((run.estimator_inputs.beta - run.truth.inputs.beta).cwiseAbs().maxCoeff() > 1e-3);
  BOOST_TEST(run.max_disturbance <= 2e-4);
  BOOST_TEST(run.max_disturbance > 1e-4);
  // Sensor 1 (period 20): readings at steps 20, 40, ..., each the mean of its interval
  // plus the noise of one reading.
  int arrivals = 0;
  for (int k = 0; k <= K; ++k) {
    if (std::isnan(run.readings(0, k))) continue;
    ++arrivals;
    BOOST_TEST(k % 20 == 0);
    const int state = s.sensors.StateIndices(s.network)[0];
    const double mean = run.truth.states.row(state).segment(k - 20, 20).mean();
    BOOST_TEST(std::fabs(run.readings(0, k) - mean) < 6e-3);  // 6 sigma
  }
  BOOST_TEST(arrivals == K / 20);
  // Reproducible; a different seed gives a different run.
  const rm::ProtocolRun again = rm::SimulateProtocol(s, s.seed);
  BOOST_TEST((again.truth.states - run.truth.states).cwiseAbs().maxCoeff() == 0.0);
  const rm::ProtocolRun other = rm::SimulateProtocol(s, 4);
  BOOST_TEST((other.truth.states - run.truth.states).cwiseAbs().maxCoeff() > 0.0);
  // The paper's setting is the plain simulation.
  const rm::ProtocolRun paper = rm::SimulateProtocol(s, s.seed, true);
  const rm::Simulation sim = rm::Simulate(s);
  BOOST_TEST((paper.truth.states - sim.states).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST((paper.estimator_inputs.u - sim.inputs.u).cwiseAbs().maxCoeff() == 0.0);
}

BOOST_AUTO_TEST_CASE(a_new_layout_keeps_its_sites_periods_and_gives_new_sites_their_kinds_longest) {
  // Sensors: section 2 (20 s), on-ramp 1 (30 s), off-ramp 1 (60 s).
  json j = Base();
  j["sensors"]["sections"] = {1, 2};
  j["estimation"]["sensor_periods_s"] = {10, 20, 30, 60};
  const rm::Scenario s = rm::ParseScenario(j.dump(), "s.json");
  rm::SensorLayout layout;
  layout.sections = {1, 2};  // section 2 kept (20 s), section 3 new: the sections' longest, 20 s
  layout.off_ramps = {0};    // kept: 60 s
  const rm::Scenario t = rm::WithSensorLayout(s, layout);
  BOOST_TEST(t.sensors.NumSensors() == 3);
  BOOST_TEST(t.estimation.sensor_periods_s == (std::vector<double>{20, 20, 60}), boost::test_tools::per_element());
  // No sensor of a kind in the scenario: the longest of all.
  j["sensors"]["on_ramps"] = json::array();
  j["estimation"]["sensor_periods_s"] = {10, 20, 60};
  const rm::Scenario u = rm::ParseScenario(j.dump(), "s.json");
  rm::SensorLayout ramps;
  ramps.on_ramps = {0};
  BOOST_TEST(rm::WithSensorLayout(u, ramps).estimation.sensor_periods_s == std::vector<double>{60});
  // The scenario's text says the same: parsed again, its own sensors are the layout.
  const rm::Scenario again = rm::ParseScenario(t.json_text, "t.json");
  BOOST_TEST(again.sensors.StateIndices(again.network) == t.sensors.StateIndices(t.network),
             boost::test_tools::per_element());
  BOOST_TEST(again.estimation.sensor_periods_s == t.estimation.sensor_periods_s, boost::test_tools::per_element());
  // The protocol runs with it (one period per sensor).
  const rm::ProtocolRun run = rm::SimulateProtocol(t, 4);
  BOOST_TEST(run.readings.rows() == 3);
  // A layout the network does not have is refused.
  rm::SensorLayout bad;
  bad.sections = {7};
  BOOST_CHECK_THROW(rm::WithSensorLayout(s, bad), rampart::InputError);
}

BOOST_AUTO_TEST_SUITE_END()
