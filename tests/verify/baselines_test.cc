// Baseline estimators and the estimation study (include/rampart/verify/baselines.h,
// estimation_study.h): hand-computed references, causality, reproducibility, bad input.
#include <cmath>
#include <limits>
#include <string>

#include <boost/test/unit_test.hpp>

#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/baselines.h"
#include "rampart/verify/estimation_study.h"
#include "../three_cells_protocol.h"

namespace rm = rampart::model;
namespace rv = rampart::verify;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Five one-lane sections, no ramps; sensors at sections 1 and 5 (n = 5, p = 2).
rm::Network Line() {
  rm::Network n;
  n.num_sections = 5;
  n.cell_length = 200.0;
  n.time_step = 1.0;
  return n;
}

/// The shared three-cell protocol scenario with sensors on sections 1 and 3 (noise variance
/// 1e-6), 300 steps and a protocol of measured inputs, every sensor every 10 s.
std::string BaselinesScenario() {
  nlohmann::json j = rampart::testing::ThreeCellsProtocolScenario();
  j["sensors"] = {{"sections", {1, 3}}, {"on_ramps", {1}}, {"off_ramps", {1}}, {"noise_variance", 1e-6}};
  j["steps"] = 300;
  j["estimation"] = {{"inputs", "measured"},
                     {"demand_noise_relative", 0.1},
                     {"demand_bias_relative", 0.05},
                     {"process_disturbance_veh_per_m", 0.0002},
                     {"measurement_noise_std_veh_per_m", 0.001},
                     {"sensor_periods_s", 10},
                     {"training_seed", 4}};
  return j.dump();
}

}  // namespace

BOOST_AUTO_TEST_SUITE(baselines_test)

BOOST_AUTO_TEST_CASE(interpolation_and_hold_follow_the_latest_reading) {
  const rm::Network net = Line();
  rv::SensorGeometry g;
  g.sensor_states = {0, 4};
  // Readings: sensor 1 reads 0.01 at column 0 and 0.03 at column 2; sensor 2 reads 0.05 at column 0.
  Eigen::MatrixXd y = Eigen::MatrixXd::Constant(2, 4, kNaN);
  y(0, 0) = 0.01;
  y(1, 0) = 0.05;
  y(0, 2) = 0.03;
  const Eigen::MatrixXd open = Eigen::MatrixXd::Zero(5, 4);
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(5, 0.02);
  const Eigen::MatrixXd in = rv::InterpolateDetectors(net, g, y, open, x0);
  // Column 0 is x0; column 1 uses column 0's readings: linear between 0.01 (section 1) and 0.05 (section 5).
  BOOST_TEST(in(2, 0) == 0.02);
  BOOST_TEST(in(2, 1) == 0.03, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(in(1, 1) == 0.02, boost::test_tools::tolerance(1e-15));
  // Column 2 still holds column 0's readings (causal: column 2's reading is not yet usable).
  BOOST_TEST(in(1, 2) == 0.02, boost::test_tools::tolerance(1e-15));
  // Column 3 uses the new 0.03 at section 1: section 2 = 0.75 * 0.03 + 0.25 * 0.05.
  BOOST_TEST(in(1, 3) == 0.035, boost::test_tools::tolerance(1e-15));
  const Eigen::MatrixXd hold = rv::HoldUpstreamDetector(net, g, y, open, x0);
  BOOST_TEST(hold(3, 3) == 0.03);  // section 4 holds section 1's detector
  BOOST_TEST(hold(4, 3) == 0.05);  // section 5 has its own
}

BOOST_AUTO_TEST_CASE(adaptive_smoothing_reproduces_a_uniform_field) {
  // A field that is the same at every detector and time is reproduced exactly by both
  // kernels (the weights are normalised), whatever the regime weight.
  const rm::Network net = Line();
  rv::SensorGeometry g;
  g.sensor_states = {0, 2, 4};
  Eigen::MatrixXd y = Eigen::MatrixXd::Constant(3, 200, kNaN);
  for (int k = 0; k < 200; k += 5) y.col(k).setConstant(0.04);  // congested per-lane density
  const Eigen::MatrixXd open = Eigen::MatrixXd::Zero(5, 200);
  const Eigen::MatrixXd z = rv::AdaptiveSmoothing(net, g, y, open, Eigen::VectorXd::Zero(5), {});
  for (int k = 1; k < 200; ++k)
    for (int i = 0; i < 5; ++i) BOOST_TEST(z(i, k) == 0.04, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(enkf_is_seeded_and_checks_its_options) {
  const rm::Scenario s = rm::ParseScenario(BaselinesScenario(), "s.json");
  const rm::ActmModel model(s.network);
  const rm::ProtocolRun run = rm::SimulateProtocol(s, s.seed);
  const std::vector<int> states = s.sensors.StateIndices(s.network);
  rv::EnsembleKalmanOptions o;
  o.ensemble_size = 20;
  const Eigen::VectorXd x0 = 0.5 * s.network.CriticalDensities();
  const rv::EnsembleKalmanRun a = rv::RunEnsembleKalman(model, o, states, run.estimator_inputs, run.readings, x0);
  const rv::EnsembleKalmanRun b = rv::RunEnsembleKalman(model, o, states, run.estimator_inputs, run.readings, x0);
  BOOST_TEST((a.estimates - b.estimates).cwiseAbs().maxCoeff() == 0.0);
  // Readings every 10 steps arrive at 10, 20, ..., 300 = K; the one at K only ends the horizon.
  BOOST_TEST(a.analyses == s.steps / 10 - 1);
  o.ensemble_size = 1;
  std::string error;
  BOOST_TEST(!o.IsValid(&error));
  BOOST_TEST(error.find("ensemble size") != std::string::npos);
  BOOST_CHECK_THROW(rv::RunEnsembleKalman(model, o, states, run.estimator_inputs, run.readings, x0),
                    std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(study_metrics_split_and_seeds) {
  const rm::Scenario s = rm::ParseScenario(BaselinesScenario(), "s.json");
  rv::EstimationStudyOptions o;
  o.ukf_q_grid = {1e-6, 1e-5};
  o.ukf_r_grid = {1e-5};
  o.enkf.ensemble_size = 10;
  const rv::EstimationStudy study = rv::RunEstimationStudy(s, nullptr, o);
  BOOST_TEST(study.training_seed == 4u);
  BOOST_TEST(study.test_seed == 3u);
  BOOST_TEST(study.results.size() == 7u);  // every estimator but the observer (no gain file)
  for (const auto& r : study.results) {
    const rv::EstimationMetrics& m = r.metrics;
    // Per section free^2 + congested^2 = rms^2 (the definition of the split).
    for (int i = 0; i < 3; ++i)
      BOOST_TEST(std::pow(m.per_section_free_rms[i], 2) + std::pow(m.per_section_congested_rms[i], 2) ==
                     std::pow(m.per_state_rms[i], 2),
                 boost::test_tools::tolerance(1e-9));
    BOOST_TEST(m.free_cells + m.congested_cells == 3LL * s.steps);
  }
  // The tuned UKF picked the best training point of the grid.
  BOOST_TEST(study.tuning.q.size() == 2u);
  BOOST_TEST(study.tuning.best_training_rmse == std::min(study.tuning.training_rmse[0], study.tuning.training_rmse[1]));
  // The estimators that use readings beat the open loop under input errors and disturbance.
  BOOST_TEST(study.Find("ukf_tuned")->metrics.rmse < study.Find("open_loop")->metrics.rmse);
  // A test seed equal to the training seed is bad input.
  rm::Scenario same = s;
  same.seed = 4;
  BOOST_CHECK_THROW(rv::RunEstimationStudy(same, nullptr, o), rampart::InputError);
}

BOOST_AUTO_TEST_SUITE_END()
