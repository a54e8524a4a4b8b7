// Measurement replay (include/rampart/verify/replay.h): files written by the simulator
// replay bit for bit; dirty data is skipped and counted, or rejected with a message.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <fmt/format.h>

#include "rampart/model/input_error.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/verify/replay.h"
#include "../scratch_dir.h"
#include "../three_cells_protocol.h"

namespace rm = rampart::model;
namespace rv = rampart::verify;
namespace fs = std::filesystem;

namespace {

using rampart::testing::ScratchDir;

// Three sections (two lanes each: jam density 0.3 veh/m), on-ramp at section 2, off-ramp
// at section 3; sensors: section 2 (y1), on-ramp 1 (y2), off-ramp 1 (y3); 20 steps.
rm::Scenario Small() {
  return rm::ParseScenario(rampart::testing::ThreeCellsTwoLaneScenario(20).dump(), "three_cells.json");
}

std::string Write(const ScratchDir& d, const std::string& name, const std::string& text) {
  std::ofstream(d.dir / name) << text;
  return (d.dir / name).string();
}

std::string ErrorOf(const std::string& path, const rm::Scenario& s, rv::MeasurementReadOptions o = {}) {
  try {
    rv::ReadMeasurementCsv(path, s.network, s.sensors, o);
  } catch (const rampart::InputError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::int64_t Count(const rv::MeasurementSeries& m, int sensor, rv::SkipReason r) {
  return m.Counts()[sensor][static_cast<int>(r)];
}

}  // namespace

BOOST_AUTO_TEST_SUITE(replay_test)

// Reference: the in-memory observer on the Simulation, written out here as the paper
// states it (section III): xhat[k+1] = F(xhat[k], u[k]) + L (y[k] - C xhat[k]).
// The CSV files carry every double with 17 significant digits, which round-trips
// exactly, so the replay from files must agree to the last bit.
Eigen::MatrixXd InMemoryObserver(const rm::ActmModel& model, const rm::Simulation& sim, const Eigen::MatrixXd& L,
                                 const Eigen::MatrixXd& C, const Eigen::VectorXd& xhat0) {
  const int K = sim.NumSteps();
  Eigen::MatrixXd xhat(model.num_states(), K + 1);
  xhat.col(0) = xhat0;
  rm::StepInputs in;
  Eigen::VectorXd next(model.num_states()), innovation(C.rows());
  for (int k = 0; k < K; ++k) {
    sim.inputs.Get(k, &in);
    innovation = sim.measurements.col(k);
    innovation.noalias() -= C * xhat.col(k);
    model.Step(xhat.col(k), in, next);
    next.noalias() += L * innovation;  // the product accumulates into F(xhat, u)
    xhat.col(k + 1) = next;
  }
  return xhat;
}

BOOST_AUTO_TEST_CASE(replay_of_simulate_files_is_bit_for_bit) {
  rm::Scenario scenario = rm::DefaultScenario();
  scenario.steps = 400;
  const rm::Simulation sim = rm::Simulate(scenario);
  ScratchDir d("replay_bits");
  rm::WriteSimulationFiles(d.dir, scenario, sim);
  const rm::Network& net = scenario.network;
  const rm::ActmModel model(net);
  const Eigen::MatrixXd C = scenario.sensors.OutputMatrix(net);
  const Eigen::MatrixXd L = 0.4 * C.transpose();  // any gain will do for the round trip
  const Eigen::VectorXd xhat0 = 0.5 * net.CriticalDensities();
  const Eigen::MatrixXd reference = InMemoryObserver(model, sim, L, C, xhat0);

  rv::MeasurementReadOptions ro;
  ro.range_check = false;  // the paper's noise (std 0.032 veh/m) makes small densities negative
  const rv::MeasurementSeries m =
      rv::ReadMeasurementCsv((d.dir / "measurements.csv").string(), net, scenario.sensors, ro);
  BOOST_REQUIRE(m.last_step == 400);
  BOOST_TEST((m.y.array() == sim.measurements.array()).all());
  const rm::InputProfile inputs = rv::ReadInputCsvWithUnits((d.dir / "inputs.csv").string(), net, 400,
                                                            scenario.split_ratio, scenario.xi);
  BOOST_TEST((inputs.u.array() == sim.inputs.u.array()).all());
  const rv::ReplayRun run = rv::ReplayObserver(model, L, scenario.sensors.StateIndices(net), inputs, m.y, xhat0);
  BOOST_REQUIRE(run.estimates.cols() == reference.cols());
  BOOST_TEST((run.estimates.array() == reference.array()).all());
  BOOST_TEST(run.skipped == 0);
  BOOST_TEST(run.corrections == 400 * 13);

  // With the range check on, the negative readings are skipped and counted.
  const rv::MeasurementSeries checked =
      rv::ReadMeasurementCsv((d.dir / "measurements.csv").string(), net, scenario.sensors, {});
  std::int64_t negative = 0;
  for (int i = 0; i < sim.measurements.rows(); ++i)
    for (int k = 0; k <= 400; ++k) negative += sim.measurements(i, k) < 0.0 || sim.measurements(i, k) > net.JamDensity(scenario.sensors.StateIndices(net)[i]);
  std::int64_t counted = 0;
  for (int i = 0; i < 13; ++i) counted += Count(checked, i, rv::SkipReason::kOutOfRange);
  BOOST_TEST(negative > 0);
  BOOST_TEST(counted == negative);
}

BOOST_AUTO_TEST_CASE(skipped_sensor_means_its_column_of_L_is_not_applied) {
  const rm::Scenario s = Small();
  const rm::ActmModel model(s.network);
  const rm::InputProfile inputs = s.BuildInputProfile();
  const std::vector<int> states = s.sensors.StateIndices(s.network);
  Eigen::MatrixXd L(s.network.NumStates(), 3);
  L.setConstant(0.05);
  Eigen::MatrixXd y = Eigen::MatrixXd::Constant(3, 21, 0.02);
  Eigen::MatrixXd y_nan = y;
  y_nan.row(1).setConstant(std::numeric_limits<double>::quiet_NaN());
  Eigen::MatrixXd L0 = L;
  L0.col(1).setZero();
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(s.network.NumStates());
  const rv::ReplayRun a = rv::ReplayObserver(model, L, states, inputs, y_nan, x0);
  const rv::ReplayRun b = rv::ReplayObserver(model, L0, states, inputs, y, x0);
  // a applies the arrived columns one by one, b the dense L0 y: the same terms, summed in
  // an order that may differ by rounding (relative 1e-14 over 20 steps).
  BOOST_TEST((a.estimates - b.estimates).cwiseAbs().maxCoeff() <= 1e-14 * b.estimates.cwiseAbs().maxCoeff());
  BOOST_TEST(a.skipped == 20);
  BOOST_TEST(a.corrections == 40);

  // UKF: sensor 2 missing at every step equals a UKF built without sensor 2
  // (same arithmetic; tolerance 1e-12 relative for the state copies between filters).
  rv::UnscentedKalmanFilter::Options uo;
  uo.state_lower = Eigen::VectorXd::Zero(s.network.NumStates());
  uo.state_upper = s.network.JamDensities();
  const rv::ReplayRun u = rv::ReplayUkf(model, uo, states, inputs, y_nan, x0);
  Eigen::MatrixXd y2(2, 21);
  y2.row(0) = y.row(0);
  y2.row(1) = y.row(2);
  const rv::ReplayRun u2 = rv::ReplayUkf(model, uo, {states[0], states[2]}, inputs, y2, x0);
  BOOST_TEST((u.estimates - u2.estimates).cwiseAbs().maxCoeff() <= 1e-12 * u2.estimates.cwiseAbs().maxCoeff());
  BOOST_TEST(u.skipped == 20);
}

BOOST_AUTO_TEST_CASE(dirty_data_is_counted) {
  const rm::Scenario s = Small();
  ScratchDir d("replay_dirty");
  // Row of step 2 missing; a NaN and an empty cell; an out-of-range reading (0.5 veh/m >
  // 0.3 veh/m jam density of two lanes); a flagged reading; no column for off-ramp 1.
  const std::string path = Write(d, "y.csv",
                                 "time_s,y1_section_2,on_ramp_1,y1_section_2_flag\n"
                                 "0,0.02,0.01,0\n"
                                 "1,nan,0.01,0\n"
                                 "3,0.5,,0\n"
                                 "4,0.03,0.01,1\n");
  const rv::MeasurementSeries m = rv::ReadMeasurementCsv(path, s.network, s.sensors, {});
  BOOST_TEST(m.last_step == 4);
  BOOST_TEST(Count(m, 0, rv::SkipReason::kUsed) == 1);
  BOOST_TEST(Count(m, 0, rv::SkipReason::kMissingValue) == 1);
  BOOST_TEST(Count(m, 0, rv::SkipReason::kOutOfRange) == 1);
  BOOST_TEST(Count(m, 0, rv::SkipReason::kFlagged) == 1);
  BOOST_TEST(Count(m, 0, rv::SkipReason::kNoRow) == 1);
  BOOST_TEST(Count(m, 1, rv::SkipReason::kUsed) == 3);
  BOOST_TEST(Count(m, 1, rv::SkipReason::kMissingValue) == 1);
  BOOST_TEST(Count(m, 2, rv::SkipReason::kMissingColumn) == 4);
  BOOST_TEST(Count(m, 2, rv::SkipReason::kNoRow) == 1);
  BOOST_TEST(std::isnan(m.y(0, 3)));
  BOOST_REQUIRE(m.warnings.size() == 1u);
  BOOST_TEST(Contains(m.warnings[0], "no column for sensor 3"));
  const std::string json = rv::ReplaySummaryJson(s, m, path, nullptr, nullptr, nullptr, nullptr);
  BOOST_TEST(Contains(json, "\"out_of_range\": 1"));
  BOOST_TEST(Contains(json, "\"flagged\": 1"));
}

// A detector that reads above the jam density most of the time (a saturated loop, a wrong
// effective vehicle length) leaves its state to the model: a warning names it with the
// counts; scattered out-of-range readings (the case above) do not.
BOOST_AUTO_TEST_CASE(a_sensor_mostly_out_of_range_is_named_in_a_warning) {
  // On-ramp 1 reads 0.01, then 5, 5 and 7 veh/m (its jam density is far below).
  std::string text = "time_s,y1_section_2,on_ramp_1,off_ramp_1\n";
  int k = 0;
  for (const char* ramp : {"0.01", "5", "5", "7"}) text += fmt::format("{},0.02,{},0.01\n", k++, ramp);
  ScratchDir d("replay_saturated");
  const rm::Scenario s = Small();
  const std::string path = Write(d, "y.csv", text);
  const rv::MeasurementSeries m = rv::ReadMeasurementCsv(path, s.network, s.sensors, {});
  BOOST_TEST(Count(m, 1, rv::SkipReason::kOutOfRange) == 3);
  BOOST_REQUIRE(m.warnings.size() == 1u);
  BOOST_TEST(Contains(m.warnings[0], "sensor 2"), m.warnings[0]);
  BOOST_TEST(Contains(m.warnings[0], "3 of 4 readings"), m.warnings[0]);
  BOOST_TEST(Contains(m.warnings[0], "largest 7"), m.warnings[0]);
  // Without the range check the readings are kept and nothing is said.
  rv::MeasurementReadOptions keep;
  keep.range_check = false;
  BOOST_TEST(rv::ReadMeasurementCsv(path, s.network, s.sensors, keep).warnings.empty());
}

BOOST_AUTO_TEST_CASE(bad_files_are_errors_naming_the_row) {
  const rm::Scenario s = Small();
  ScratchDir d("replay_bad");
  struct BadFile {
    std::string text;
    std::vector<std::string> expected;  ///< parts of the error message
  };
  const std::vector<BadFile> bad = {
      {"time_s,section_2\n0,0.01\n2,0.01\n1,0.01\n", {"line 4", "increasing time"}},
      {"time_s,section_2\n0,0.01\n0,0.01\n", {"line 3"}},
      {"time_s,section_2\n0,0.01\n1.5,0.01\n", {"line 3, column 'time_s'", "step grid"}},
      {"time_s,section_3\n0,0.01\n", {"column 'section_3'", "a cell without a sensor"}},
      {"time_s,speed\n0,0.01\n", {"an unknown column"}},
      {"# units: section_2=veh/mile\ntime_s,section_2\n0,0.01\n", {"units of 'section_2'"}},
      {"section_2\n0.01\n", {"'time_s' or 'step'"}},
      {"time_s,section_2\n0,abc\n", {"line 2, column 'section_2'"}},
  };
  for (size_t k = 0; k < bad.size(); ++k) {
    const std::string error = ErrorOf(Write(d, "bad" + std::to_string(k) + ".csv", bad[k].text), s);
    for (const std::string& part : bad[k].expected) BOOST_TEST(Contains(error, part), error);
  }
}

BOOST_AUTO_TEST_CASE(unit_variants) {
  const rm::Scenario s = Small();
  ScratchDir d("replay_units");
  rv::MeasurementReadOptions o;
  o.effective_vehicle_length_m = 5.0;
  // 30 veh/km = 0.03 veh/m; occupancy 10 % on a two-lane section with L_eff = 5 m:
  // 2 * 0.10 / 5 = 0.04 veh/m; on the one-lane on-ramp 5 % gives 0.01 veh/m.
  const rv::MeasurementSeries km = rv::ReadMeasurementCsv(
      Write(d, "a.csv", "# units: section_2=veh/km\nstep,section_2\n0,30\n"), s.network, s.sensors, o);
  BOOST_TEST(km.y(0, 0) == 0.03, boost::test_tools::tolerance(1e-15));
  const rv::MeasurementSeries occ = rv::ReadMeasurementCsv(
      Write(d, "b.csv", "# units: section_2=%, on_ramp_1=percent\ntime_s,section_2,on_ramp_1\n0,10,5\n"), s.network,
      s.sensors, o);
  BOOST_TEST(occ.y(0, 0) == 0.04, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(occ.y(1, 0) == 0.01, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(occ.saturated[0] == 0);
  // A vehicle standing on the loops (100 %) reads a queue's density, lanes / 7.5 m
  // (model::LoopDensity), not 2 / 5 m; the capped readings are counted and warned about.
  const rv::MeasurementSeries stand = rv::ReadMeasurementCsv(
      Write(d, "c.csv", "# units: section_2=%\nstep,section_2\n0,100\n1,80\n2,20\n"), s.network, s.sensors, o);
  BOOST_TEST(stand.y(0, 0) == 2.0 / 7.5, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(stand.y(0, 1) == 2.0 / 7.5, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(stand.y(0, 2) == 0.08, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(stand.saturated[0] == 2);
  BOOST_TEST_REQUIRE(!stand.warnings.empty());
  BOOST_TEST(Contains(stand.warnings.back(), "2 occupancy readings"), stand.warnings.back());
  rv::MeasurementReadOptions tight = o;
  tight.jam_spacing_m = 4.0;  // closer than a vehicle is long
  BOOST_CHECK_THROW(rv::ReadMeasurementCsv((d.dir / "c.csv").string(), s.network, s.sensors, tight), rampart::InputError);
  // Flows in veh/h in an input file.
  const std::string inputs = Write(d, "u.csv",
                                   "# units: f_in=veh/h, fhat_1=veh/h\n"
                                   "time_s,f_in,f_out,fhat_1,fcheck_1\n0,1800,1.5,360,1\n1,3600,1.5,0,1\n");
  const rm::InputProfile u = rv::ReadInputCsvWithUnits(inputs, s.network, 2, s.split_ratio, s.xi);
  BOOST_TEST(u.u(0, 0) == 0.5, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(u.u(0, 1) == 1.0, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(u.u(2, 0) == 0.1, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(u.beta(0, 1) == 0.2);
}

BOOST_AUTO_TEST_SUITE_END()
