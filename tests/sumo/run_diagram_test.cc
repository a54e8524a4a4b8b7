// The imported corridor's diagram from its own samples (sumo/src/run_diagram.cc): on
// samples drawn from a known triangle with a queue behind cell 4, the rules of
// include/rampart/sumo/run_diagram.h recover v_f, the capacity and w_c exactly.
#include "rampart/sumo/run_diagram.h"

#include <boost/test/unit_test.hpp>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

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

// C_i: each cell's capacity from its own discharge samples. Cell 4 discharges its queue
// at 0.6 veh/s in ten windows; cell 6 is made a second bottleneck in the last five: its
// upstream cell 5 queues and it discharges 0.45, 0.46, .., 0.49 (median 0.47, the
// reference); a third discharging cell with two samples (fewer than min_samples = 3) is
// not calibrated, and neither is any other cell.
BOOST_AUTO_TEST_CASE(cell_capacity_from_the_cells_own_discharge) {
  Samples s = QueueBehindCellFour();
  s.density.conservativeResize(7, Eigen::NoChange);
  s.flow.conservativeResize(7, Eigen::NoChange);
  s.density.row(6) = s.density.row(5);
  s.flow.row(6) = s.flow.row(5);
  for (int k = 15; k < 20; ++k) {
    s.flow(4, k) = 0.4;
    s.density(4, k) = kJam - 0.4 / kWave;  // cell 5 queued
    s.flow(5, k) = s.flow(6, k) = 0.45 + 0.01 * (k - 15);
    s.density(5, k) = s.density(6, k) = s.flow(5, k) / kVf;
  }
  for (int k = 0; k < 2; ++k) {  // cell 6 queued twice in light traffic: cell 7 discharges
    s.flow(5, k) = 0.2;
    s.density(5, k) = kJam - 0.2 / kWave;
  }
  const auto r = rm::RunDiagramCalibration::Calibrate(s.density, s.flow, {});
  BOOST_REQUIRE(r.is_success());
  BOOST_REQUIRE(r.cell_capacities.size() == 7u);
  BOOST_TEST(r.cell_capacities[3].calibrated);
  BOOST_TEST(r.cell_capacities[3].num_discharge == 10);
  BOOST_TEST(r.cell_capacities[3].capacity_veh_per_s_per_lane == kCapacity, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(r.cell_capacities[5].calibrated);
  BOOST_TEST(r.cell_capacities[5].num_discharge == 5);
  BOOST_TEST(r.cell_capacities[5].capacity_veh_per_s_per_lane == 0.47, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(!r.cell_capacities[6].calibrated);
  BOOST_TEST(r.cell_capacities[6].num_discharge == 2);
  for (int i : {0, 1, 2, 4}) {
    BOOST_TEST(!r.cell_capacities[i].calibrated, "cell " << i + 1);
    BOOST_TEST(r.cell_capacities[i].num_discharge == 0, "cell " << i + 1);
  }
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

BOOST_AUTO_TEST_CASE(merge_share_from_the_windows_with_a_queue_on_the_ramp) {
  // The reference diagram; a two-lane merge cell (row 0), an on-ramp that queues in the
  // last six of twelve windows (row 1) and one that never does (row 2). In the queued
  // windows the ramp's flow is the model's merge r = xi a min(rho_m - rho, C / w_c)
  // (docs/model.md, eq. 8) with xi = 1.3 m/s, at merge densities on both sides of the kink.
  rm::FundamentalDiagram fd;
  fd.free_flow_speed = kVf;
  fd.critical_density = kCapacity / kVf;
  fd.jam_density = kJam;
  fd.congestion_wave_speed = kWave;
  constexpr double kXi = 1.3, kLanes = 2.0;
  Eigen::MatrixXd rho = Eigen::MatrixXd::Constant(3, 12, 0.01), q = Eigen::MatrixXd::Constant(3, 12, 0.2);
  const double merge_density[6] = {0.02, 0.03, 0.05, 0.07, 0.09, 0.11};
  for (int k = 6; k < 12; ++k) {
    rho(0, k) = merge_density[k - 6];
    rho(1, k) = 0.08;  // above rho_c = 0.024: a queue on the ramp
    q(1, k) = kXi * kLanes * std::min(kJam - rho(0, k), kCapacity / kWave);
  }
  const std::vector<rm::RunDiagramCalibration::MergeRows> rows = {{1, 0, kLanes}, {2, 0, kLanes}};
  const auto shares = rm::RunDiagramCalibration::CalibrateMergeShares(rho, q, fd, rows, {});
  BOOST_REQUIRE(shares.size() == 2u);
  BOOST_TEST(shares[0].calibrated);
  BOOST_TEST(shares[0].num_queued == 6);
  BOOST_TEST(shares[0].xi_m_per_s == kXi, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(!shares[1].calibrated);  // never queued: xi is not seen by the data
  BOOST_TEST(shares[1].num_queued == 0);
  // A ramp that merges more than any xi <= w_c allows is cut to w_c; a jammed ramp that
  // merges nothing gives xi = 0; rows out of range throw.
  q.row(1).tail(6) *= 10.0;
  BOOST_TEST(rm::RunDiagramCalibration::CalibrateMergeShares(rho, q, fd, rows, {})[0].xi_m_per_s == kWave);
  q.row(1).tail(6).setZero();
  BOOST_TEST(rm::RunDiagramCalibration::CalibrateMergeShares(rho, q, fd, rows, {})[0].xi_m_per_s == 0.0);
  BOOST_CHECK_THROW(rm::RunDiagramCalibration::CalibrateMergeShares(rho, q, fd, {{3, 0, kLanes}}, {}),
                    std::invalid_argument);
}

BOOST_AUTO_TEST_SUITE_END()
