// The SUMO bridge (include/rampart/sumo/sumo.h): a short SUMO run of a 3-cell network.
// Skipped with a message when sumo or netconvert is not installed.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "rampart/model/csv_table.h"
#include "rampart/model/scenario.h"
#include "rampart/sumo/sumo.h"
#include "../three_cells_protocol.h"

namespace rm = rampart::model;
namespace fs = std::filesystem;

namespace {

bool Have(const char* program) {
  return std::system((std::string("command -v ") + program + " > /dev/null 2>&1").c_str()) == 0;
}

// Three sections of 200 m with two lanes, an on-ramp at section 2, an off-ramp at
// section 3, sensors on section 2, the on-ramp and the off-ramp; 600 s of a steady
// mainline demand of 0.8 veh/s (2880 veh/h) and 0.15 veh/s on the ramp, the off-ramp's
// exit open (1 veh/s), no demand variation.
std::string SumoTestScenario() {
  nlohmann::json j = rampart::testing::ThreeCellsTwoLaneScenario(600);
  j["inputs"]["generator"]["off_ramp_exit_capacity_veh_per_s"] = 1.0;
  j["inputs"]["generator"]["relative_variation"] = 0.0;
  return j.dump();
}

double Column(const rm::CsvTable& t, const std::string& name, int row) {
  const int c = t.Column(name);
  BOOST_REQUIRE_MESSAGE(c >= 0, t.source << ": no column " << name);
  return t.Number(row, c);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(sumo_test)

BOOST_AUTO_TEST_CASE(three_cell_run_conserves_vehicles) {
  if (!Have("sumo") || !Have("netconvert")) {
    BOOST_TEST_MESSAGE("sumo or netconvert not installed: SUMO bridge test skipped");
    return;
  }
  const fs::path dir = fs::temp_directory_path() / ("rampart_sumo_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "sumo");
  fs::create_directories(dir / "out");
  const rm::Scenario scenario = rm::ParseScenario(SumoTestScenario(), "three_cells.json");
  rm::SumoExportOptions ex;
  ex.detector_period_seconds = 10.0;
  const rm::SumoExportSummary es = rm::ExportSumo(scenario, dir / "sumo", ex);
  BOOST_TEST_MESSAGE(es.BriefReport());
  // Loops: 2 lanes on section 2 (3 with netconvert's added ramp lanes) + 1 + 1.
  BOOST_TEST(es.num_detectors >= 4);
  std::string message;
  BOOST_REQUIRE_MESSAGE(rm::RunSumo(dir / "sumo", "sumo", &message), message);
  rm::SumoConvertOptions cv;
  const rm::SumoConvertSummary s = rm::ConvertSumoOutputs(dir / "sumo", dir / "out", cv);
  BOOST_TEST_MESSAGE(s.BriefReport());
  BOOST_TEST(s.steps == 600);
  // Demand 0.95 veh/s for 600 s is about 570 vehicles; all are inserted in free flow.
  BOOST_TEST(s.vehicles_entered > 450.0);
  BOOST_TEST(s.vehicles_entered < 690.0);

  // (1) Conservation in the ground truth: vehicles in the cells equal entered - left up
  // to the vehicles crossing a boundary within the step (edgeData averages over the
  // step, counts whole vehicles): measured here, at most 3 vehicles in any step and
  // no drift (mean offset 0.02 vehicles over the run).
  BOOST_TEST(s.conservation_error <= 4.0);

  const rm::CsvTable flows = rm::ReadCsvTable((dir / "out" / "flows.csv").string());
  const rm::CsvTable inputs = rm::ReadCsvTable((dir / "out" / "inputs.csv").string());
  const rm::CsvTable states = rm::ReadCsvTable((dir / "out" / "states.csv").string());
  const rm::CsvTable det = rm::ReadCsvTable((dir / "out" / "detectors.csv").string());
  BOOST_REQUIRE(flows.rows.size() == 600u);
  BOOST_REQUIRE(inputs.rows.size() == 600u);
  BOOST_REQUIRE(states.rows.size() == 600u);
  // (2) The inputs file carries the same vehicles as the counts: T sum_k (f_in + fhat_1)
  // equals the counted inflow, exactly (600 s is a whole number of 10 s input periods).
  double in_inputs = 0.0, in_counts = 0.0;
  for (int k = 0; k < 600; ++k) {
    in_inputs += Column(inputs, "f_in", k) + Column(inputs, "fhat_1", k);
    in_counts += Column(flows, "inflow_veh_per_s", k);
  }
  BOOST_TEST(in_inputs == in_counts, boost::test_tools::tolerance(1e-9));
  double cumulative = 0.0, mean_offset = 0.0, max_offset = 0.0;
  for (int k = 0; k < 600; ++k) {
    cumulative += Column(flows, "inflow_veh_per_s", k) - Column(flows, "outflow_veh_per_s", k);
    const double offset = Column(flows, "vehicles_in_cells", k) - cumulative;
    mean_offset += offset / 600.0;
    max_offset = std::max(max_offset, std::fabs(offset));
  }
  BOOST_TEST_MESSAGE("vehicles in cells minus entered-left: mean " << mean_offset << ", max " << max_offset);
  BOOST_TEST(std::fabs(mean_offset) <= 0.5);
  BOOST_TEST(max_offset <= 5.0);
  BOOST_TEST(in_counts == s.vehicles_entered, boost::test_tools::tolerance(1e-9));
  // (3) The loops on section 2 count every vehicle that passed the middle of section 2:
  // the inflow (entry and on-ramp) minus the vehicles still upstream of the loops at the
  // end (in section 1, on the on-ramp and in section 2) - within one detector interval
  // of traffic (10 s at up to 1 veh/s) plus those vehicles.
  double loop_count = 0.0;
  for (size_t q = 0; q < det.rows.size(); ++q)
    loop_count += Column(det, "y1_section_2_flow_veh_per_h", static_cast<int>(q)) *
                  (Column(det, "interval_end_s", q) - Column(det, "interval_begin_s", q)) / 3600.0;
  const int last = 599;
  const double upstream = 200.0 * (Column(states, "rho_1", last) + Column(states, "rho_2", last) +
                                   Column(states, "rhohat_1", last));
  BOOST_TEST_MESSAGE("loop count " << loop_count << ", inflow " << in_counts << ", upstream " << upstream);
  BOOST_TEST(std::fabs(loop_count - (in_counts - upstream)) <= 0.5 * upstream + 10.0);
  // (4) Measured densities agree with the truth on average within the occupancy
  // model's error (L_eff = 5 m ignores the speed-dependent gaps): 25 % over the run.
  const rm::CsvTable meas = rm::ReadCsvTable((dir / "out" / "measurements.csv").string());
  BOOST_TEST(meas.units.at("y1_section_2") == "veh/m");
  double truth_mean = 0.0, meas_mean = 0.0;
  for (int k = 0; k < 600; ++k) {
    truth_mean += Column(states, "rho_2", k) / 600.0;
    meas_mean += Column(meas, "y1_section_2", k) / 600.0;
  }
  BOOST_TEST_MESSAGE("section 2 mean density: truth " << truth_mean << ", loops " << meas_mean);
  BOOST_TEST(meas_mean == truth_mean, boost::test_tools::tolerance(0.25));
  // The converted scenario parses and points at inputs.csv.
  const rm::Scenario converted = rm::LoadScenario((dir / "out" / "scenario.json").string());
  BOOST_TEST(converted.steps == 599);
  BOOST_TEST(rm::ToString(converted.input_source) == "csv");
  if (!std::getenv("RAMPART_KEEP_SUMO_TEST_DIR")) fs::remove_all(dir);
}

BOOST_AUTO_TEST_SUITE_END()
