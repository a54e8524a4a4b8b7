// Multi-rate causal alignment (include/rampart/model/multirate.h): a reading of the
// interval [t0, t0 + P) is usable from step (t0 + P) / T, never earlier.
#include <cmath>

#include <boost/test/unit_test.hpp>

#include "rampart/model/input_error.h"
#include "rampart/model/multirate.h"

namespace rm = rampart::model;

BOOST_AUTO_TEST_SUITE(multirate_test)

BOOST_AUTO_TEST_CASE(aggregate_is_causal_and_averages_its_interval) {
  // Two sensors, 1 s steps: periods 3 and 2 steps; values = step index (sensor 1)
  // and 10 x step index (sensor 2). Reference: hand-computed interval means.
  Eigen::MatrixXd per_step(2, 8);
  for (int k = 0; k < 8; ++k) {
    per_step(0, k) = k;
    per_step(1, k) = 10.0 * k;
  }
  rm::SensorSchedule s;
  s.period_steps = {3, 2};
  const Eigen::MatrixXd y = rm::AggregateCausal(per_step, s);
  // Sensor 1: interval 0..2 arrives at step 3 (mean 1), 3..5 at step 6 (mean 4).
  for (int k = 0; k < 8; ++k) {
    if (k == 3) BOOST_TEST(y(0, k) == 1.0);
    else if (k == 6) BOOST_TEST(y(0, k) == 4.0);
    else BOOST_TEST(std::isnan(y(0, k)));
  }
  // Sensor 2: 0..1 at step 2 (mean 5), 2..3 at 4 (25), 4..5 at 6 (45).
  BOOST_TEST(y(1, 2) == 5.0);
  BOOST_TEST(y(1, 4) == 25.0);
  BOOST_TEST(y(1, 6) == 45.0);
  BOOST_TEST(std::isnan(y(1, 0)));
  BOOST_TEST(std::isnan(y(1, 1)));
  BOOST_TEST(std::isnan(y(1, 3)));
  // Causality: changing a value at step k never changes a column <= k.
  Eigen::MatrixXd changed = per_step;
  changed(0, 4) = 1000.0;
  const Eigen::MatrixXd y2 = rm::AggregateCausal(changed, s);
  for (int k = 0; k <= 4; ++k) BOOST_TEST((std::isnan(y(0, k)) ? std::isnan(y2(0, k)) : y2(0, k) == y(0, k)));
  BOOST_TEST(y2(0, 6) != y(0, 6));
}

BOOST_AUTO_TEST_CASE(every_step_schedule_is_a_one_step_delay) {
  rm::SensorSchedule s;
  s.period_steps = {1};
  BOOST_TEST(s.IsEveryStep());
  Eigen::MatrixXd per_step(1, 4);
  per_step << 1, 2, 3, 4;
  const Eigen::MatrixXd y = rm::AggregateCausal(per_step, s);
  BOOST_TEST(std::isnan(y(0, 0)));
  BOOST_TEST(y(0, 1) == 1.0);
  BOOST_TEST(y(0, 3) == 3.0);
}

BOOST_AUTO_TEST_CASE(periods_and_usable_steps) {
  BOOST_TEST(rm::PeriodsInSteps({20, 30, 60}, 1.0, "f", "periods")[2] == 60);
  BOOST_TEST(rm::PeriodsInSteps({30}, 0.5, "f", "periods")[0] == 60);
  BOOST_CHECK_THROW(rm::PeriodsInSteps({2.5}, 1.0, "f", "periods"), rampart::InputError);
  BOOST_CHECK_THROW(rm::PeriodsInSteps({0.0}, 1.0, "f", "periods"), rampart::InputError);
  BOOST_TEST(rm::UsableStep(30.0, 1.0) == 30);
  BOOST_TEST(rm::UsableStep(30.2, 1.0) == 31);  // off the grid: the next step
  rm::SensorSchedule s;
  s.period_steps = {2, 3};
  BOOST_TEST(s.Hyperperiod() == 6);
  // Over one hyperperiod: {}, {1}, {2}, {1, 2} all occur.
  BOOST_TEST(s.ArrivalPatterns().size() == 4u);
  BOOST_CHECK_THROW(s.Validate(3, "f", "periods"), rampart::InputError);
}

BOOST_AUTO_TEST_CASE(align_places_readings_at_their_usable_step) {
  const std::vector<rm::IntervalReading> r = {{0, 0.0, 30.0, 0.02}, {1, 30.0, 60.0, 0.03}};
  const Eigen::MatrixXd y = rm::AlignCausal(r, 2, 60, 1.0, "det.csv");
  BOOST_TEST(y(0, 30) == 0.02);
  BOOST_TEST(std::isnan(y(0, 29)));
  BOOST_TEST(y(1, 60) == 0.03);
  // A reading usable after the horizon is bad input, naming the file.
  try {
    rm::AlignCausal(r, 2, 59, 1.0, "det.csv");
    BOOST_FAIL("expected an InputError");
  } catch (const rampart::InputError& e) {
    BOOST_TEST(std::string(e.what()).find("det.csv") != std::string::npos);
    BOOST_TEST(std::string(e.what()).find("after the horizon") != std::string::npos);
  }
}

BOOST_AUTO_TEST_SUITE_END()
