// The imported corridor's diagram from its own samples (sumo/src/run_diagram.cc): on
// samples drawn from a known triangle with a queue behind cell 4, the rules of
// include/rampart/sumo/run_diagram.h recover v_f, the capacity and w_c exactly.
#include "rampart/sumo/run_diagram.h"

#include <boost/test/unit_test.hpp>
#include <cmath>
#include <stdexcept>

namespace rm = rampart::model;

namespace {

// The reference triangle (per lane): v_f = 25 m/s, C = 0.6 veh/s, rho_m = 1/7.5 veh/m,
// so rho_c = 0.024 veh/m and the continuous w_c = C / (rho_m - rho_c).
constexpr double kVf = 25.0, kCapacity = 0.6, kJam = 1.0 / 7.5;
const double kWave = kCapacity / (kJam - kCapacity / kVf);

struct Samples {
  Eigen::MatrixXd density, flow;
};

// Six cells, twenty windows: light traffic (0.3 veh/s) in the first ten; in the last ten
// cells 1-3 are queued at 0.5 veh/s on the congested branch, cell 4 discharges the
// capacity and cells 5-6 carry it in free flow.
Samples QueueBehindCellFour() {
  Samples s{Eigen::MatrixXd::Constant(6, 20, 0.3 / kVf), Eigen::MatrixXd::Constant(6, 20, 0.3)};
  for (int k = 10; k < 20; ++k) {
    for (int i = 0; i < 3; ++i) {
      s.flow(i, k) = 0.5;
      s.density(i, k) = kJam - 0.5 / kWave;  // on q = w_c (rho_m - rho)
    }
    for (int i = 3; i < 6; ++i) {
      s.flow(i, k) = kCapacity;
      s.density(i, k) = kCapacity / kVf;
    }
  }
  return s;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(run_diagram_test)

BOOST_AUTO_TEST_CASE(recovers_the_triangle_from_a_queue_and_its_discharge) {
  const Samples s = QueueBehindCellFour();
  const auto r = rm::RunDiagramCalibration::Calibrate(s.density, s.flow, {});
  BOOST_TEST_MESSAGE(r.BriefReport());
  BOOST_REQUIRE(r.is_success());
  BOOST_TEST(r.num_samples == 120);
  BOOST_TEST(r.num_congested == 30);
  BOOST_TEST(r.num_discharge == 10);  // cell 4 in the last ten windows
  BOOST_TEST(r.diagram.free_flow_speed == kVf, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(r.diagram.Capacity() == kCapacity, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(r.diagram.congestion_wave_speed == kWave, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(r.diagram.jam_density == kJam);
  BOOST_TEST(r.capacity_source.find("median discharge") != std::string::npos);
  BOOST_TEST(r.wave_source.find("median of q / (rho_m - rho)") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(free_flow_speed_keeps_the_vehicle_count) {
  // Free samples at different speeds: v_f = sum q / sum rho, so sum (q / v_f) = sum rho.
  Eigen::MatrixXd rho(2, 3), q(2, 3);
  rho << 0.010, 0.012, 0.020, 0.008, 0.016, 0.011;
  q << 0.30, 0.33, 0.50, 0.25, 0.42, 0.31;
  const auto r = rm::RunDiagramCalibration::Calibrate(rho, q, {});
  BOOST_REQUIRE(r.is_success());
  BOOST_TEST(r.num_congested == 0);
  BOOST_TEST((q.array() / r.diagram.free_flow_speed).sum() == rho.sum(), boost::test_tools::tolerance(1e-12));
  // No queue: the capacity is the largest flow seen, w_c the continuous triangle's.
  BOOST_TEST(r.diagram.Capacity() == 0.50, boost::test_tools::tolerance(1e-12));
  const double rho_c = r.diagram.critical_density;
  BOOST_TEST(r.diagram.congestion_wave_speed == 0.50 / (kJam - rho_c), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(r.capacity_source.find("no queue discharge") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(wave_speed_is_clamped_and_bad_input_refused) {
  Samples s = QueueBehindCellFour();
  rm::RunDiagramCalibration::Options o;
  o.min_wave_speed_m_per_s = 7.0;  // above the samples' 5.49 m/s
  o.max_wave_speed_m_per_s = 8.0;
  const auto r = rm::RunDiagramCalibration::Calibrate(s.density, s.flow, o);
  BOOST_REQUIRE(r.is_success());
  BOOST_TEST(r.diagram.congestion_wave_speed == 7.0);
  BOOST_TEST(r.wave_source.find("clamped") != std::string::npos);
  // A wave below the continuous triangle's (queued samples denser than the triangle's)
  // is raised to it, so that the supply at rho_c stays the capacity.
  for (int k = 10; k < 20; ++k)
    for (int i = 0; i < 3; ++i) {
      s.flow(i, k) = 0.2;
      s.density(i, k) = kJam - 0.2 / 3.0;  // on a 3 m/s wave
    }
  const auto slow = rm::RunDiagramCalibration::Calibrate(s.density, s.flow, {});
  BOOST_REQUIRE(slow.is_success());
  BOOST_TEST(slow.diagram.congestion_wave_speed == kWave, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(slow.wave_source.find("raised to the continuous") != std::string::npos);
  // Too few samples is a status; wrong sizes and impossible options throw.
  const auto empty = rm::RunDiagramCalibration::Calibrate(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(2, 2), {});
  BOOST_TEST(!empty.is_success());
  BOOST_TEST(rm::ToString(empty.status) == "InsufficientData");
  BOOST_CHECK_THROW(rm::RunDiagramCalibration::Calibrate(s.density, s.flow.leftCols(3), {}), std::invalid_argument);
  o.congested_speed_fraction = 1.5;
  BOOST_CHECK_THROW(rm::RunDiagramCalibration::Calibrate(s.density, s.flow, o), std::invalid_argument);
}

BOOST_AUTO_TEST_SUITE_END()
