// RMSE as the seed paper defines it (section IV.B): a hand computation.
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <stdexcept>

#include "rampart/verify/metrics.h"

BOOST_AUTO_TEST_SUITE(metrics_test)

BOOST_AUTO_TEST_CASE(rmse_matches_hand_computation_on_tiny_trajectory) {
  // Two states, k_f = 3 steps; column k-1 is e[k].
  Eigen::MatrixXd e(2, 3);
  e << 1.0, -2.0, 2.0,  //
      0.0, 3.0, 4.0;
  // By hand: rms_1 = sqrt((1 + 4 + 4) / 3) = sqrt(3);
  //          rms_2 = sqrt((0 + 9 + 16) / 3) = 5 / sqrt(3);
  //          RMSE  = sqrt(3) + 5 / sqrt(3) = 8 / sqrt(3) = 4.618802153517006.
  const Eigen::VectorXd rms = rampart::verify::PerStateRms(e);
  BOOST_REQUIRE_EQUAL(rms.size(), 2);
  BOOST_CHECK_CLOSE(rms[0], std::sqrt(3.0), 1e-12);
  BOOST_CHECK_CLOSE(rms[1], 5.0 / std::sqrt(3.0), 1e-12);
  BOOST_CHECK_CLOSE(rampart::verify::PaperRmse(e), 4.618802153517006, 1e-12);
  // Not the root of the mean over all entries: sqrt(34 / 6) = 2.380476.
  BOOST_CHECK_GT(std::abs(rampart::verify::PaperRmse(e) - std::sqrt(34.0 / 6.0)), 1.0);
}

BOOST_AUTO_TEST_CASE(empty_trajectory_is_bad_input) {
  BOOST_CHECK_THROW(rampart::verify::PaperRmse(Eigen::MatrixXd(3, 0)), std::invalid_argument);
}

BOOST_AUTO_TEST_SUITE_END()
