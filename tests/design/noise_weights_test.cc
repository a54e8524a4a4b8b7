// Disturbance weights from a training run (include/rampart/design/noise_weights.h):
// exact values on constructed data, the protocol's weights, Bw and Dw from them, and a
// weighted design whose gain trusts the noisier sensor less.
#include <cmath>
#include <string>

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/design/noise_weights.h"
#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "../three_cells_protocol.h"
#include "multiplier_request.h"

namespace rd = rampart::design;
namespace rm = rampart::model;
using json = nlohmann::json;

namespace {

// Three sections, on-ramp and off-ramp at 2; sensors: sections 1 and 3, both ramps: the
// protocol tests' scenario with the paper's fundamental diagram, every sensor every step.
json Base() {
  json j = rampart::testing::ThreeCellsPaperDiagramScenario();
  j["initial_state"] = {{"sections_veh_per_m", 0.012}, {"on_ramps_veh_per_m", 0.002}, {"off_ramps_veh_per_m", 0.002}};
  j["steps"] = 300;
  j["seed"] = 1;
  j["estimation"]["sensor_periods_s"] = {1, 1, 1, 1};
  j["estimation"]["training_seed"] = 2;
  return j;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(noise_weights_test)

// The truth is the model's own run with the estimators' inputs: the model error is 0 at
// every horizon (the same Step, so exactly 0); readings = truth + c_i give sigma_v = |c_i|.
BOOST_AUTO_TEST_CASE(exact_on_constructed_data) {
  json j = Base();
  j.erase("estimation");
  const rm::Scenario s = rm::ParseScenario(j.dump(), "s.json");
  const rm::Simulation sim = rm::Simulate(s);
  const rm::ActmModel model(s.network);
  const std::vector<int> states = s.sensors.StateIndices(s.network);
  const double offsets[] = {1e-3, -2e-3, 0.0, 5e-4};
  Eigen::MatrixXd y(4, sim.states.cols());
  for (int i = 0; i < 4; ++i) y.row(i) = sim.states.row(states[i]).array() + offsets[i];
  for (int k = 0; k < y.cols(); k += 2) y(0, k) = NAN;  // sensor 1 reads every other step
  for (int horizon : {1, 7}) {
    rd::NoiseWeightOptions o;
    o.horizon_steps = horizon;
    const rd::NoiseWeights w = rd::EstimateNoiseWeights(model, sim.inputs, sim.states, y, states, o, "test");
    BOOST_TEST(w.model_error_std.cwiseAbs().maxCoeff() == 0.0);
    for (int i = 0; i < 4; ++i) BOOST_TEST(w.sensor_error_std[i] == std::abs(offsets[i]), boost::test_tools::tolerance(1e-12));
    BOOST_TEST(w.readings_used == 4 * y.cols() - (y.cols() + 1) / 2);
    // s = 2e-3 (sensor 2); every model weight and sensor 3 at the floor 0.01.
    Eigen::MatrixXd Bw, Dw;
    w.DisturbanceMatrices(&Bw, &Dw);
    BOOST_TEST(Bw.rows() == 5);
    BOOST_TEST(Bw.cols() == 9);
    BOOST_TEST(Dw.rows() == 4);
    BOOST_TEST(Bw(0, 0) == 0.01);
    BOOST_TEST(Bw.rightCols(4).cwiseAbs().maxCoeff() == 0.0);
    BOOST_TEST(Dw(0, 5) == 0.5, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(Dw(1, 6) == 1.0, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(Dw(2, 7) == 0.01);
    BOOST_TEST(Dw(3, 8) == 0.25, boost::test_tools::tolerance(1e-12));
  }
  rd::NoiseWeightOptions bad;
  bad.horizon_steps = 1000;  // longer than the run
  BOOST_CHECK_THROW(rd::EstimateNoiseWeights(model, sim.inputs, sim.states, y, states, bad, "test"),
                    rampart::InputError);
  y.row(2).setConstant(NAN);  // a sensor without any reading
  BOOST_CHECK_THROW(rd::EstimateNoiseWeights(model, sim.inputs, sim.states, y, states, {}, "test"),
                    rampart::InputError);
}

// The protocol's run: the truth has a disturbance and the estimators measured inputs, so
// the model error is positive; the reading error is at least near the reading noise
// (std 1e-3, one reading per step here); the same seed gives the same weights.
BOOST_AUTO_TEST_CASE(protocol_training_run) {
  const rm::Scenario s = rm::ParseScenario(Base().dump(), "s.json");
  const rd::NoiseWeights w = rd::NoiseWeightsFromProtocol(s, {});
  BOOST_TEST(w.source == "protocol");
  BOOST_TEST(w.training_seed == 2u);
  BOOST_TEST(w.model_error_std.minCoeff() > 0.0);
  for (int i = 0; i < 4; ++i) BOOST_TEST(w.sensor_error_std[i] > 0.8e-3);
  const rd::NoiseWeights again = rd::NoiseWeightsFromProtocol(s, {});
  BOOST_TEST((again.model_error_std - w.model_error_std).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST(again.data_fingerprint == w.data_fingerprint);
  json j = Base();
  j.erase("estimation");
  BOOST_CHECK_THROW(rd::NoiseWeightsFromProtocol(rm::ParseScenario(j.dump(), "s.json"), {}), rampart::InputError);
}

// A sensor whose readings are 20 times noisier than the others gets a smaller gain
// column than in the unweighted design, and the gain file records the weights.
BOOST_AUTO_TEST_CASE(weighted_design_trusts_the_noisy_sensor_less) {
  const rm::Scenario s = rm::ParseScenario(Base().dump(), "s.json");
  const rd::DesignContext context = rd::MakeDesignContext(s);
  rd::DesignRequest request = rampart::testing::MultiplierRequest(context);
  const rd::DesignOutcome plain = rd::RunDesign(context, request);
  BOOST_TEST_REQUIRE(plain.summary.is_certified(), plain.summary.message);
  rd::NoiseWeights w;
  w.source = "protocol";
  w.model_error_std = Eigen::VectorXd::Constant(5, 1e-3);
  w.sensor_error_std = Eigen::VectorXd::Constant(4, 1e-3);
  w.sensor_error_std[1] = 2e-2;  // section 3
  request.problem.weights = w;
  const rd::DesignOutcome weighted = rd::RunDesign(context, request);
  BOOST_TEST_REQUIRE(weighted.summary.is_certified(), weighted.summary.message);
  BOOST_TEST(weighted.gains.noise_weights.present());
  BOOST_TEST(weighted.gains.Dw(1, 6) == 1.0);
  BOOST_TEST(weighted.gains.Dw(0, 5) == 0.05, boost::test_tools::tolerance(1e-12));
  const double plain_norm = plain.gains.L.col(1).norm(), weighted_norm = weighted.gains.L.col(1).norm();
  BOOST_TEST(weighted_norm < 0.5 * plain_norm, "gain column of section 3: weighted " << weighted_norm << ", plain "
                                                                                     << plain_norm);
}

BOOST_AUTO_TEST_SUITE_END()
