// `rampart import sumo` (sumo/src/sumo_import.cc, docs/sumo.md "Importing a SUMO
// network") on three networks of different geometry built here with netconvert (a lane
// drop with auxiliary ramp lanes, long edges cut into cells, a one-lane corridor run in
// SUMO), and its refusals of bad input. Skipped with a message when SUMO is absent.
#include "rampart/sumo/sumo_import.h"

#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "rampart/model/csv_table.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/sumo/sumo.h"
#include "../scratch_dir.h"

namespace fs = std::filesystem;
namespace rm = rampart::model;

namespace {

bool HaveSumo() {
  for (const char* p : {"netconvert", "sumo"})
    if (std::system((std::string("command -v ") + p + " > /dev/null 2>&1").c_str()) != 0) return false;
  return true;
}

using rampart::testing::ScratchDir;

// netconvert from plain nodes and edges; true on success.
bool Netconvert(const ScratchDir& d, bool ramps_guess) {
  const std::string cmd = "cd '" + d.dir.string() +
                          "' && netconvert --node-files n.nod.xml --edge-files e.edg.xml --no-turnarounds true" +
                          (ramps_guess ? " --ramps.guess true" : "") + " -o net.net.xml > nc.log 2>&1";
  return std::system(cmd.c_str()) == 0;
}

rm::SumoImportOptions Options(const ScratchDir& d) {
  rm::SumoImportOptions o;
  o.net_path = (d.dir / "net.net.xml").string();
  return o;
}

// Expects ImportSumo to refuse with a message containing every fragment, and to write nothing.
void ExpectRefused(const rm::SumoImportOptions& o, const fs::path& out, const std::vector<std::string>& fragments) {
  try {
    rm::WriteDirectoryAtomically(out, [&](const fs::path& dir) { rm::ImportSumo(o, dir); });
    BOOST_FAIL("accepted bad input");
  } catch (const rampart::InputError& e) {
    for (const std::string& f : fragments)
      BOOST_TEST(std::string(e.what()).find(f) != std::string::npos, "'" << f << "' not in: " << e.what());
  }
  BOOST_TEST(!fs::exists(out));
}

const char* kStraightNodes = R"(<nodes><node id="a" x="0" y="0"/><node id="b" x="1500" y="0"/>
  <node id="c" x="3000" y="0"/><node id="d" x="4500" y="0"/><node id="x" x="1800" y="-200"/>
  <node id="y" x="3300" y="-200"/></nodes>)";
const char* kStraightEdges = R"(<edges><edge id="A" from="a" to="b" numLanes="1" speed="25"/>
  <edge id="B" from="b" to="c" numLanes="1" speed="25"/><edge id="C" from="c" to="d" numLanes="1" speed="25"/>
  <edge id="X" from="b" to="x" numLanes="1" speed="15"/><edge id="Y" from="c" to="y" numLanes="1" speed="15"/></edges>)";

// One lane: A -> B -> C, an on-ramp R joining at the end of A, an off-ramp X leaving after B.
void WriteRampNetwork(const ScratchDir& d) {
  d.Write("n.nod.xml", R"(<nodes><node id="a" x="0" y="0"/><node id="b" x="800" y="0"/>
    <node id="c" x="1600" y="0"/><node id="d" x="2400" y="0"/><node id="r" x="500" y="-150"/>
    <node id="x" x="1900" y="-150"/></nodes>)");
  d.Write("e.edg.xml", R"(<edges><edge id="A" from="a" to="b" numLanes="1" speed="25"/>
    <edge id="B" from="b" to="c" numLanes="1" speed="25"/><edge id="C" from="c" to="d" numLanes="1" speed="25"/>
    <edge id="R" from="r" to="b" numLanes="1" speed="15"/><edge id="X" from="c" to="x" numLanes="1" speed="15"/></edges>)");
}

// Four one-lane 400 m edges A -> B -> C -> D at 25 m/s and 20 windows of 60 s of edge data
// with two bottlenecks: in windows 1-5 C is queued (5 m/s) and D discharges 0.45 veh/s; in
// windows 11-20 A is queued and B, C, D carry 0.6 veh/s; 0.3 veh/s free flow otherwise.
// So cell B has 10 discharge samples at 0.6, cell D 5 at 0.45 (the references of
// capacity_per_cell_from_each_cells_discharge), the median of all 15 is 0.6.
std::string TwoBottleneckEdgeData() {
  std::string xml = "<meandata>\n";
  for (int w = 0; w < 20; ++w) {
    xml += "<interval begin=\"" + std::to_string(60 * w) + "\" end=\"" + std::to_string(60 * (w + 1)) + "\" id=\"ed\">\n";
    for (const char e : std::string("ABCD")) {
      double q = 0.3, v = 25.0;
      if (w < 5 && e == 'C') v = 5.0;
      if (w < 5 && e == 'D') q = 0.45;
      if (w >= 10 && e == 'A') v = 5.0;
      if (w >= 10 && e != 'A') q = 0.6;
      char line[200];
      std::snprintf(line, sizeof line, "<edge id=\"%c\" sampledSeconds=\"%.9g\" speed=\"%.9g\" departed=\"%d\"/>\n", e,
                    q / v * 400.0 * 60.0, v, e == 'A' ? 18 : 0);
      xml += line;
    }
    xml += "</interval>\n";
  }
  return xml + "</meandata>\n";
}

/// Four one-lane 400 m edges in a row (netconvert), TwoBottleneckEdgeData as the edge data
/// and one cell per edge: the import options of the two tests that read that data.
rm::SumoImportOptions TwoBottleneckImport(const ScratchDir& d) {
  d.Write("n.nod.xml", R"(<nodes><node id="a" x="0" y="0"/><node id="b" x="400" y="0"/><node id="c" x="800" y="0"/>
    <node id="d" x="1200" y="0"/><node id="e" x="1600" y="0"/></nodes>)");
  d.Write("e.edg.xml", R"(<edges><edge id="A" from="a" to="b" numLanes="1" speed="25"/>
    <edge id="B" from="b" to="c" numLanes="1" speed="25"/><edge id="C" from="c" to="d" numLanes="1" speed="25"/>
    <edge id="D" from="d" to="e" numLanes="1" speed="25"/></edges>)");
  BOOST_REQUIRE(Netconvert(d, false));
  d.Write("ed.xml", TwoBottleneckEdgeData());
  rm::SumoImportOptions o = Options(d);
  o.edgedata_path = (d.dir / "ed.xml").string();
  o.target_cell_length_m = 400.0;
  return o;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(sumo_import_test)

// The import's capacity per cell (docs/sumo.md, "Capacity per cell") on TwoBottleneckEdgeData:
// cell 4 gets its own 0.45 veh/s (below the lane-scaled 0.6) in the scenario and import.json,
// cell 2 is calibrated at the lane-scaled value, cells 1 and 3 (no discharge) keep it; with
// --cell-capacity lane-scaled the scenario has no capacities.
BOOST_AUTO_TEST_CASE(capacity_per_cell_from_each_cells_discharge) {
  if (!HaveSumo()) {
    BOOST_TEST_MESSAGE("netconvert or sumo not installed: import test skipped");
    return;
  }
  ScratchDir d("import_capacity");
  rm::SumoImportOptions o = TwoBottleneckImport(d);
  fs::create_directory(d.dir / "out");
  rm::ImportSumo(o, d.dir / "out");
  const rm::Scenario sc = rm::LoadScenario((d.dir / "out" / "scenario.json").string());
  BOOST_REQUIRE(sc.network.num_sections == 4);
  BOOST_REQUIRE(sc.network.capacities.size() == 4u);
  const double lane_scaled = sc.network.fd.free_flow_speed * sc.network.fd.critical_density;
  BOOST_TEST(lane_scaled == 0.6, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(sc.network.capacities[3] == 0.45, boost::test_tools::tolerance(1e-12));
  for (int i : {0, 1, 2}) BOOST_TEST(sc.network.capacities[i] == lane_scaled, boost::test_tools::tolerance(1e-12));
  std::ifstream report(d.dir / "out" / "import.json");
  const nlohmann::json caps = nlohmann::json::parse(report)["capacities"];
  BOOST_REQUIRE(caps.size() == 4u);
  const int samples[4] = {0, 10, 0, 5};
  for (int i = 0; i < 4; ++i) {
    BOOST_TEST(caps[i]["discharge_samples"].get<int>() == samples[i], "cell " << i + 1);
    BOOST_TEST(caps[i]["capacity_veh_per_s"].get<double>() == sc.network.capacities[i], "cell " << i + 1);
    BOOST_TEST(caps[i]["source"].get<std::string>().rfind(samples[i] >= 3 ? "calibrated" : "lane-scaled", 0) == 0u,
               "cell " << i + 1 << ": " << caps[i]["source"]);
  }
  o.calibrate_cell_capacities = false;
  fs::create_directory(d.dir / "plain");
  rm::ImportSumo(o, d.dir / "plain");
  BOOST_TEST(rm::LoadScenario((d.dir / "plain" / "scenario.json").string()).network.capacities.empty());
}

// The vehicle count (docs/sumo.md, "Vehicle count") on TwoBottleneckEdgeData (60 s windows,
// T = 1 s): SUMO's first window is its mean over [0, 60 s), its state at 30 s, so the model
// starts there, at step k0 = 30 from that mean; vehicle_count.csv has SUMO's count at every
// step and the model's from k0 on (nan before), and import.json's figures are those of the
// steps k >= k0, recomputed here from the CSV.
BOOST_AUTO_TEST_CASE(vehicle_count_starts_at_the_first_windows_middle) {
  if (!HaveSumo()) {
    BOOST_TEST_MESSAGE("netconvert or sumo not installed: import test skipped");
    return;
  }
  ScratchDir d("import_count_start");
  rm::SumoImportOptions o = TwoBottleneckImport(d);
  fs::create_directory(d.dir / "out");
  const rm::SumoImportSummary s = rm::ImportSumo(o, d.dir / "out");
  BOOST_TEST(s.vehicle_count_first_step == 30);
  std::ifstream report(d.dir / "out" / "import.json");
  const nlohmann::json count = nlohmann::json::parse(report).at("vehicle_count");
  BOOST_TEST(count.at("first_step").get<int>() == 30);
  const rm::CsvTable t = rm::ReadCsvTable((d.dir / "out" / "vehicle_count.csv").string());
  BOOST_REQUIRE(t.rows.size() == 1200u);
  const int c_sumo = t.Column("sumo_vehicles"), c_model = t.Column("model_vehicles");
  double sumo = 0.0, diff = 0.0;
  for (int k = 0; k < 1200; ++k) {
    BOOST_TEST(std::isfinite(t.Number(k, c_sumo)), "step " << k);
    if (k < 30) {
      BOOST_TEST(std::isnan(t.Number(k, c_model)), "step " << k);
      continue;
    }
    sumo += t.Number(k, c_sumo);
    diff += std::fabs(t.Number(k, c_model) - t.Number(k, c_sumo));
  }
  // The model starts from SUMO's first window mean (36 vehicles in four 400 m cells: A and B
  // carry 0.3 veh/s at 25 m/s, C 0.3 veh/s at 5 m/s, D 0.45 veh/s at 25 m/s).
  BOOST_TEST(t.Number(30, c_model) == t.Number(30, c_sumo), boost::test_tools::tolerance(1e-12));
  BOOST_TEST(t.Number(0, c_sumo) == 400.0 * (0.6 / 25.0 + 0.3 / 5.0 + 0.45 / 25.0), boost::test_tools::tolerance(1e-9));
  BOOST_TEST(s.vehicle_count_relative_error == diff / sumo, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(s.sumo_vehicles_mean == sumo / 1170.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(s.vehicle_count_relative_error > 0.0);
}

// Network 1: the example's lane drop (3 -> 2 lanes) and two on-ramps and an off-ramp with
// netconvert's auxiliary lanes: the split pieces are merged into cells, ramps attach where they join.
BOOST_AUTO_TEST_CASE(lane_drop_and_auxiliary_lanes) {
  if (!HaveSumo()) {
    BOOST_TEST_MESSAGE("netconvert or sumo not installed: import test skipped");
    return;
  }
  const char* src = std::getenv("RAMPART_SOURCE_DIR");
  BOOST_REQUIRE(src);
  ScratchDir d("import_lanedrop");
  const fs::path ex = fs::path(src) / "examples" / "bring_your_own";
  fs::copy_file(ex / "corridor.nod.xml", d.dir / "n.nod.xml");
  fs::copy_file(ex / "corridor.edg.xml", d.dir / "e.edg.xml");
  BOOST_REQUIRE(Netconvert(d, true));
  const fs::path out = d.dir / "out";
  fs::create_directory(out);
  const rm::SumoImportSummary s = rm::ImportSumo(Options(d), out);
  BOOST_TEST_MESSAGE(s.BriefReport());
  const std::vector<std::string> mainline = {"m1", "m2", "m3-AddedOnRampEdge", "m3", "m3-AddedOffRampEdge",
                                             "m4", "m5-AddedOnRampEdge", "m5"};
  BOOST_TEST(s.mainline == mainline, boost::test_tools::per_element());
  BOOST_TEST(s.num_on_ramps == 2);
  BOOST_TEST(s.num_off_ramps == 1);
  // Segments between ramp nodes (the lane drop at n1 is not one): 1400, 600, 800 and 1000 m,
  // cut near 200 m.
  BOOST_TEST(s.num_sections == 7 + 3 + 4 + 5);
  const rm::Scenario sc = rm::LoadScenario((out / "scenario.json").string());
  BOOST_TEST(sc.network.Lanes(0) == 3);
  BOOST_TEST(sc.network.Lanes(3) == 2);
  BOOST_TEST(sc.network.on_ramp_sections[0] == 7);   // first cell after n2 (1400 m)
  BOOST_TEST(sc.network.off_ramp_sections[0] == 9);  // last cell before n3 (2000 m)
  BOOST_TEST(sc.network.upstream_queue);
  bool merged_aux = false;
  for (const std::string& m : s.merged) merged_aux = merged_aux || m.find("m3-AddedOnRampEdge") != std::string::npos;
  BOOST_TEST(merged_aux);
}

// Network 2: 1500 m edges cut into cells (each shares its edge by length, reported as a
// guess); two off-ramps; a mainline override that skips the search.
BOOST_AUTO_TEST_CASE(long_edges_are_cut_into_cells) {
  if (!HaveSumo()) {
    BOOST_TEST_MESSAGE("netconvert or sumo not installed: import test skipped");
    return;
  }
  ScratchDir d("import_long");
  d.Write("n.nod.xml", kStraightNodes);
  d.Write("e.edg.xml", kStraightEdges);
  BOOST_REQUIRE(Netconvert(d, false));
  fs::create_directory(d.dir / "out");
  rm::SumoImportOptions o = Options(d);
  o.target_cell_length_m = 300.0;
  const rm::SumoImportSummary s = rm::ImportSumo(o, d.dir / "out");
  BOOST_TEST(s.num_sections == 15);
  BOOST_TEST(s.num_off_ramps == 2);
  BOOST_TEST(s.num_on_ramps == 0);
  bool shared = false;
  for (const std::string& g : s.guessed) shared = shared || g.find("shared by length") != std::string::npos;
  BOOST_TEST(shared);
  o.mainline = {"A", "B", "C"};
  fs::remove_all(d.dir / "out");
  fs::create_directory(d.dir / "out");
  BOOST_TEST(rm::ImportSumo(o, d.dir / "out").num_sections == 15);
  o.mainline = {"A", "C"};  // not connected
  ExpectRefused(o, d.dir / "bad", {"--mainline", "'C'"});
}

// Network 3: one lane, an on-ramp and an off-ramp, run in SUMO for 600 s with 30 s edge
// data and E1 loops: truth, inputs and sensors come out; the imported model's vehicles
// track SUMO's (the figure is printed; the bound here is loose, docs/sumo.md has the measure).
BOOST_AUTO_TEST_CASE(sumo_run_imports_with_truth_and_sensors) {
  if (!HaveSumo()) {
    BOOST_TEST_MESSAGE("netconvert or sumo not installed: import test skipped");
    return;
  }
  ScratchDir d("import_run");
  WriteRampNetwork(d);
  BOOST_REQUIRE(Netconvert(d, false));
  d.Write("r.rou.xml", R"(<routes><flow id="m" from="A" to="C" begin="0" end="600" vehsPerHour="900"/>
    <flow id="mx" from="A" to="X" begin="0" end="600" vehsPerHour="150"/>
    <flow id="r" from="R" to="C" begin="0" end="600" vehsPerHour="200"/></routes>)");
  d.Write("d.add.xml", R"(<additional><inductionLoop id="LB" lane="B_0" pos="400" period="30" file="loops.xml"/>
    <inductionLoop id="LR" lane="R_0" pos="100" period="60" file="loops.xml"/>
    <edgeData id="e" period="30" file="ed.xml" excludeEmpty="false"/></additional>)");
  const std::string cmd = "cd '" + d.dir.string() +
                          "' && sumo -n net.net.xml -r r.rou.xml -a d.add.xml -b 0 -e 600 --time-to-teleport -1 "
                          "--seed 7 --no-step-log true > sumo.log 2>&1";
  BOOST_REQUIRE(std::system(cmd.c_str()) == 0);
  rm::SumoImportOptions o = Options(d);
  o.edgedata_path = (d.dir / "ed.xml").string();
  o.detectors_path = (d.dir / "d.add.xml").string();
  fs::create_directory(d.dir / "out");
  const rm::SumoImportSummary s = rm::ImportSumo(o, d.dir / "out");
  BOOST_TEST_MESSAGE(s.BriefReport());
  BOOST_TEST(s.steps == 600);
  BOOST_TEST(s.num_sensors == 2);
  BOOST_TEST(s.has_truth);
  BOOST_TEST(s.sumo_vehicles_mean > 10.0);
  // Measured 0.0980 with the diagram and the on-ramp's merge share calibrated from this run
  // (the ramp queues), the model started at the first window's middle; started at step 0,
  // 0.106 (0.145 with the default xi = w_c / 2, 0.32 with the guessed diagram): the 2 %
  // target is missed on this short one-lane run (docs/sumo.md, "Vehicle count").
  BOOST_TEST(s.diagram_source == "calibrated");
  BOOST_TEST(s.vehicle_count_relative_error < 0.13);
  BOOST_TEST(s.sumo_state_vehicles_mean.size() == 14u);
  {
    // The guessed diagram (capacity 0.5 veh/s per lane) counts worse on the same run;
    // an override wins over the calibration.
    rm::SumoImportOptions g = o;
    g.calibrate_diagram = false;
    fs::create_directory(d.dir / "guessed");
    const rm::SumoImportSummary sg = rm::ImportSumo(g, d.dir / "guessed");
    BOOST_TEST(sg.diagram_source == "guessed");
    BOOST_TEST(sg.vehicle_count_relative_error > s.vehicle_count_relative_error + 0.05);
    g = o;
    g.capacity_veh_per_s_per_lane = 0.45;
    fs::create_directory(d.dir / "override");
    rm::ImportSumo(g, d.dir / "override");
    const rm::Scenario so = rm::LoadScenario((d.dir / "override" / "scenario.json").string());
    BOOST_TEST(so.network.fd.Capacity() == 0.45, boost::test_tools::tolerance(1e-9));
  }
  for (const char* f : {"states.csv", "truth.csv", "measurements.csv", "inputs.csv", "fd_samples.csv", "import.json"})
    BOOST_TEST(fs::exists(d.dir / "out" / f), f);
  const rm::Scenario sc = rm::LoadScenario((d.dir / "out" / "scenario.json").string());
  BOOST_TEST(sc.steps == 599);
  BOOST_TEST(sc.sensors.NumSensors() == 2);
  // The merge share of the one on-ramp (it queues in 6 windows) is calibrated, reported,
  // and is the one the scenario and its inputs carry.
  std::ifstream report(d.dir / "out" / "import.json");
  const nlohmann::json rep = nlohmann::json::parse(report);
  BOOST_REQUIRE(rep.at("merge_shares").size() == 1u);
  const double xi = rep["merge_shares"][0].at("xi_m_per_s").get<double>();
  BOOST_TEST_MESSAGE("merge share: " << rep["merge_shares"][0].dump());
  BOOST_TEST(sc.xi.size() == 1u);
  BOOST_TEST(sc.xi[0] == xi, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(sc.BuildInputProfile().xi(0, 0) == xi, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(rep["merge_shares"][0].at("source") == "calibrated");
  BOOST_TEST(xi < sc.network.fd.congestion_wave_speed / 2.0);  // below the default: SUMO's merge lets less in

  // Bad input: periods that are not multiples of T, named with the file and the element.
  o.time_step_s = 7.0;
  o.split_period_s = 7.0 * 40;
  o.calibration_period_s = 7.0 * 10;
  ExpectRefused(o, d.dir / "bad1", {"ed.xml", "<interval>", "multiples of T = 7"});
  // Detectors off every edge.
  o = Options(d);
  o.edgedata_path = (d.dir / "ed.xml").string();
  d.Write("off.add.xml", R"(<additional><inductionLoop id="L9" lane="nowhere_0" pos="4" period="30" file="loops.xml"/></additional>)");
  o.detectors_path = (d.dir / "off.add.xml").string();
  ExpectRefused(o, d.dir / "bad2", {"off.add.xml", "L9", "not in the network"});
  // Overlapping stations: two loops on one lane of one cell.
  d.Write("two.add.xml", R"(<additional><inductionLoop id="L1" lane="B_0" pos="400" period="30" file="loops.xml"/>
    <inductionLoop id="L2" lane="B_0" pos="450" period="30" file="loops.xml"/></additional>)");
  o.detectors_path = (d.dir / "two.add.xml").string();
  ExpectRefused(o, d.dir / "bad3", {"two.add.xml", "L2", "overlapping stations"});
}

// A standing queue over an E1 loop (SUMO's corridor, on-ramp 4): a vehicle stopped on the
// loop reads 100 % occupancy, 1 / L_eff = 0.2 veh/m over SUMO's 5 m car, while the queue
// holds one car per 7.5 m (car + minGap), 0.133 veh/m, the import's jam density. The reading
// is capped at 1 / jam spacing, so it passes the estimators' range check [0, rho_m]; a moving
// reading (20 % over 5 m, 0.04 veh/m) is unchanged. Synthetic detector output, netconvert only.
BOOST_AUTO_TEST_CASE(standing_queue_on_a_loop_reads_the_jam_density) {
  if (!HaveSumo()) {
    BOOST_TEST_MESSAGE("netconvert or sumo not installed: import test skipped");
    return;
  }
  ScratchDir d("import_jam");
  WriteRampNetwork(d);
  BOOST_REQUIRE(Netconvert(d, false));
  d.Write("d.add.xml", R"(<additional><inductionLoop id="LB" lane="B_0" pos="400" period="30" file="loops.xml"/>
    <inductionLoop id="LR" lane="R_0" pos="100" period="30" file="loops.xml"/></additional>)");
  d.Write("loops.xml", R"(<detector>
    <interval begin="0.00" end="30.00" id="LB" nVehContrib="12" flow="1440.00" occupancy="20.00" speed="20.00"/>
    <interval begin="0.00" end="30.00" id="LR" nVehContrib="0" flow="0.00" occupancy="100.00" speed="-1.00"/>
    <interval begin="30.00" end="60.00" id="LB" nVehContrib="12" flow="1440.00" occupancy="20.00" speed="20.00"/>
    <interval begin="30.00" end="60.00" id="LR" nVehContrib="0" flow="0.00" occupancy="100.00" speed="-1.00"/>
    </detector>)");
  rm::SumoImportOptions o = Options(d);
  o.detectors_path = (d.dir / "d.add.xml").string();
  fs::create_directory(d.dir / "out");
  rm::ImportSumo(o, d.dir / "out");
  const rm::Scenario sc = rm::LoadScenario((d.dir / "out" / "scenario.json").string());
  const rm::CsvTable m = rm::ReadCsvTable((d.dir / "out" / "measurements.csv").string());
  int ramp = -1, section = -1;
  for (size_t c = 2; c < m.header.size(); ++c)
    (m.header[c].find("on_ramp") != std::string::npos ? ramp : section) = static_cast<int>(c);
  BOOST_REQUIRE(ramp >= 0);
  BOOST_REQUIRE(section >= 0);
  BOOST_REQUIRE(m.rows.size() > 45u);
  const double jam = 1.0 / 7.5;
  BOOST_TEST(m.Number(45, ramp) == jam, boost::test_tools::tolerance(1e-12));  // 0.2 before the cap
  BOOST_TEST(m.Number(45, ramp) <= sc.network.fd.jam_density);                 // passes the range check
  BOOST_TEST(m.Number(45, section) == 0.2 / 5.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(rm::LoopDensity(100.0, 5.0, 7.5) == jam, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(rm::LoopDensity(50.0, 5.0, 7.5) == 0.1, boost::test_tools::tolerance(1e-15));
  // A jam spacing shorter than the vehicle is refused, naming the option; nothing written.
  o.jam_spacing_m = 4.0;
  ExpectRefused(o, d.dir / "bad", {"--jam-spacing", "--effective-vehicle-length"});
  rm::SumoConvertOptions c;
  c.jam_spacing_m = std::numeric_limits<double>::quiet_NaN();
  std::string error;
  BOOST_TEST(!c.IsValid(1.0, &error));
  BOOST_TEST(error.find("--jam-spacing") != std::string::npos, error);
}

// No mainline: a ring has no edge without predecessors.
BOOST_AUTO_TEST_CASE(ring_has_no_mainline) {
  if (!HaveSumo()) {
    BOOST_TEST_MESSAGE("netconvert or sumo not installed: import test skipped");
    return;
  }
  ScratchDir d("import_ring");
  d.Write("n.nod.xml", R"(<nodes><node id="a" x="0" y="0"/><node id="b" x="500" y="0"/><node id="c" x="250" y="400"/></nodes>)");
  d.Write("e.edg.xml", R"(<edges><edge id="ab" from="a" to="b" numLanes="1" speed="20"/>
    <edge id="bc" from="b" to="c" numLanes="1" speed="20"/><edge id="ca" from="c" to="a" numLanes="1" speed="20"/></edges>)");
  BOOST_REQUIRE(Netconvert(d, false));
  ExpectRefused(Options(d), d.dir / "out", {"net.net.xml", "mainline"});
}

// A diagram override that is given must be positive and finite: 0 and negative values were
// read as "unset" and silently calibrated instead. Refused before anything is read or written.
BOOST_AUTO_TEST_CASE(diagram_overrides_must_be_positive_and_finite) {
  ScratchDir d("import_overrides");
  d.Write("net.net.xml", "<net/>");
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  int k = 0;
  for (double bad : {0.0, -1.0, nan, inf})
    for (const char* option : {"--free-flow-speed", "--capacity", "--congestion-wave-speed"}) {
      rm::SumoImportOptions o = Options(d);
      std::optional<double>& v = option == std::string("--free-flow-speed") ? o.free_flow_speed_m_per_s
                                 : option == std::string("--capacity")      ? o.capacity_veh_per_s_per_lane
                                                                            : o.congestion_wave_speed_m_per_s;
      v = bad;
      std::string error;
      BOOST_TEST(!o.IsValid(&error), option << " = " << bad << " accepted");
      BOOST_TEST(error.find(option) != std::string::npos, error);
      ExpectRefused(o, d.dir / ("out" + std::to_string(k++)), {option, "a positive finite number"});
      v = 0.5;  // a positive override is valid
      BOOST_TEST(o.IsValid(&error), error);
    }
  BOOST_TEST(Options(d).IsValid(nullptr));  // unset: calibrated or guessed
}

BOOST_AUTO_TEST_SUITE_END()
