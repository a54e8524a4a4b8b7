// The crash and allocation cases of the hostile-input campaign (docs/reliability.md) as
// regression tests, through the program itself (RAMPART_CLI): SUMO bridge outputs that
// crashed `rampart sumo convert` or made it write corrupted output, and SDPA headers that
// overflowed, allocated gigabytes or were truncated. Every case exits 2, names the file
// and the field (or FILE:LINE) and leaves nothing behind in the working directory, not
// even a ".out.partial.*" folder; each group first has a valid input that exits 0, so a
// case cannot pass because the input was broken in some other way.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_sandbox.h"
#include "cli/sumo_bridge_fixture.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using rampart::testing::CliResult;
using rampart::testing::ExpectBadInput;
using rampart::testing::ReadText;
using rampart::testing::Sandbox;
using rampart::testing::WriteText;

namespace {

// --- SUMO bridge outputs, written by hand (no SUMO needed): N = 3 sections of 200 m,
// an on-ramp and an off-ramp at section 2 (n = 5 states), 4 sensors, K = 4 steps of 1 s,
// detectors aggregated over 2 s.
const char* kBridgeScenario = R"({
  "format_version": 1, "name": "hostile",
  "network": {"num_sections": 3, "cell_length_m": 200, "time_step_s": 1,
    "free_flow_speed_m_per_s": 28.8889, "congestion_wave_speed_m_per_s": 6.6667,
    "critical_density_veh_per_m": 0.0249, "jam_density_veh_per_m": 0.1333,
    "on_ramp_sections": [2], "off_ramp_sections": [2]},
  "split_ratio": 0.1,
  "sensors": {"sections": [1, 3], "on_ramps": [1], "off_ramps": [1], "noise_variance": 0.00001},
  "initial_state": {"sections_veh_per_m": 0, "on_ramps_veh_per_m": 0, "off_ramps_veh_per_m": 0},
  "steps": 4, "seed": 1,
  "inputs": {"generator": {"mainline_demand_veh_per_s": 0.3}}
})";

constexpr int kSteps = 4;

json Bridge() {
  const std::vector<double> ones(kSteps, 1.0), split(kSteps, 0.1);
  return rampart::testing::HandBridge(kBridgeScenario, kSteps, 2, {"s1", "s2", "s3", "on1", "off1"}, 3,
                                      {"l1", "l2", "l3", "l4"},
                                      {{"f_out", ones}, {"fcheck_1", ones}, {"xi_1", ones}, {"beta_1", split}});
}

std::string EdgeData(const std::function<std::string(int)>& begin_of = nullptr) {
  std::string x = "<meandata>\n";
  for (int k = 0; k < kSteps; ++k) {
    const std::string begin = begin_of ? begin_of(k) : std::to_string(k);
    x += "  <interval begin=\"" + begin + "\" end=\"" + std::to_string(k + 1) + "\" id=\"truth\">\n";
    for (const char* e : {"s1", "s2", "s3", "on1", "off1"})
      x += std::string("    <edge id=\"") + e +
           "\" sampledSeconds=\"2\" speed=\"20\" left=\"1\" entered=\"1\" departed=\"1\" arrived=\"1\"/>\n";
    x += "  </interval>\n";
  }
  return x + "</meandata>\n";
}

std::string Detectors() {
  std::string x = "<detector>\n";
  for (int q = 0; q < 2; ++q)
    for (const char* loop : {"l1", "l2", "l3", "l4"})
      x += "  <interval begin=\"" + std::to_string(2 * q) + "\" end=\"" + std::to_string(2 * q + 2) + "\" id=\"" +
           loop + "\" occupancy=\"5\" flow=\"100\"/>\n";
  return x + "</detector>\n";
}

void WriteSumoDir(const Sandbox& box, const std::string& name, const json& bridge, const std::string& edgedata,
                  const std::string& detectors = Detectors()) {
  rampart::testing::WriteSumoOutputs(box, name, bridge, edgedata, detectors);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(hostile_crash_test)

BOOST_AUTO_TEST_CASE(sumo_convert) {
  Sandbox box;
  WriteSumoDir(box, "good", Bridge(), EdgeData());
  CliResult r = RunOk(box, "sumo convert --sumo-dir good --out cv --quiet");
  // 2 s in a 1 s step on a 200 m cell: 2 vehicles / 200 m.
  BOOST_TEST(rampart::testing::Contains(ReadText(box.dir / "cv/states.csv"), "0,0,0.01,0.01,0.01,0.01,0.01"));
  fs::remove_all(box.dir / "cv");

  int dirs = 1;
  // A bridge edited by `edit`, convert must refuse it naming bridge.json and `parts`.
  auto bad_bridge = [&](const std::string& name, const std::function<void(json&)>& edit,
                        std::initializer_list<const char*> parts) {
    json b = Bridge();
    edit(b);
    WriteSumoDir(box, name, b, EdgeData());
    ++dirs;
    ExpectBadInput(box, "sumo convert --sumo-dir " + name + " --out cv", parts, dirs);
  };
  // SIGSEGV before: K = 0 (maxCoeff of an empty matrix).
  bad_bridge("steps0", [](json& b) { b["steps"] = 0; }, {"steps0/bridge.json", "'steps'", "an integer in 1.."});
  bad_bridge("stepsneg", [](json& b) { b["steps"] = -3; }, {"stepsneg/bridge.json", "'steps'"});
  bad_bridge("stepsbig", [](json& b) { b["steps"] = 1000000000; }, {"stepsbig/bridge.json", "'steps'"});
  bad_bridge("stepstext", [](json& b) { b["steps"] = "four"; }, {"stepstext/bridge.json", "'steps'"});
  // SIGSEGV before: 3 sensors more than the scenario has.
  bad_bridge("sensors7", [](json& b) { for (int s = 0; s < 3; ++s) b["sensors"].push_back({{"loops", {"x"}}}); },
             {"sensors7/bridge.json", "'sensors'", "4 entries", "7 entries"});
  // SIGFPE before: a detector period of 0.
  bad_bridge("period0", [](json& b) { b["detector_period_s"] = 0; },
             {"period0/bridge.json", "'detector_period_s'", "multiple of T"});
  bad_bridge("period15", [](json& b) { b["detector_period_s"] = 1.5; }, {"period15/bridge.json", "'detector_period_s'"});
  // Heap overflow before: a cell index out of 1..n (state 99 exited 0 with corrupted output).
  bad_bridge("state99", [](json& b) { b["cells"][0]["state"] = 99; }, {"state99/bridge.json", "'cells[0].state'", "1..5"});
  bad_bridge("state0", [](json& b) { b["cells"][1]["state"] = 0; }, {"state0/bridge.json", "'cells[1].state'"});
  bad_bridge("statetwice", [](json& b) { b["cells"][1]["state"] = 1; }, {"statetwice/bridge.json", "'cells[1].state'"});
  bad_bridge("fout", [](json& b) { b["scenario_inputs"]["f_out"].erase(0); },
             {"fout/bridge.json", "'scenario_inputs.f_out'", "4 entries"});
  bad_bridge("lastedges", [](json& b) { b["section_last_edges"] = {"s1"}; },
             {"lastedges/bridge.json", "'section_last_edges'"});
  bad_bridge("noloops", [](json& b) { b["sensors"][2]["loops"] = json::array(); },
             {"noloops/bridge.json", "'sensors[2].loops'"});

  auto bad_edgedata = [&](const std::string& name, const std::string& edgedata, const std::string& detectors,
                          std::initializer_list<const char*> parts) {
    WriteSumoDir(box, name, Bridge(), edgedata, detectors);
    ++dirs;
    ExpectBadInput(box, "sumo convert --sumo-dir " + name + " --out cv", parts, dirs);
  };
  // Double free before: an interval beginning at -5 s (seen[k] with k < 0).
  bad_edgedata("begin-5", EdgeData([](int k) { return k == 0 ? std::string("-5") : std::to_string(k); }),
               Detectors(), {"begin-5/edgedata.xml", "line 2", "'begin'", ">= 0", "-5"});
  // Exit 0 with NaN in states.csv before.
  bad_edgedata("beginnan", EdgeData([](int k) { return k == 2 ? std::string("nan") : std::to_string(k); }),
               Detectors(), {"beginnan/edgedata.xml", "'begin'", "finite"});
  std::string sampled = EdgeData();
  sampled.replace(sampled.find("sampledSeconds=\"2\""), 18, "sampledSeconds=\"inf\"");
  bad_edgedata("sampledinf", sampled, Detectors(), {"sampledinf/edgedata.xml", "'sampledSeconds'", "finite"});
  std::string huge = EdgeData([](int k) { return k == 3 ? std::string("1e300") : std::to_string(k); });
  bad_edgedata("beginhuge", huge, Detectors(), {"beginhuge/edgedata.xml", "interval"});
  std::string twice = EdgeData();
  twice.replace(twice.find("begin=\"3\" end=\"4\""), 18, "begin=\"2\" end=\"3\"");
  bad_edgedata("twice", twice, Detectors(), {"twice/edgedata.xml", "line 23", "one interval per step"});
  std::string longer = EdgeData([](int k) { return std::to_string(k == 3 ? 2 : k); });
  bad_edgedata("longer", longer, Detectors(), {"longer/edgedata.xml", "line 23", "intervals of T = 1 s"});
  std::string det = Detectors();
  det.replace(det.find("begin=\"2\""), 9, "begin=\"nan\"");
  bad_edgedata("detnan", EdgeData(), det, {"detnan/detectors.xml", "'begin'", "finite"});
  det = Detectors();
  det.replace(det.find("occupancy=\"5\""), 13, "occupancy=\"-1\"");
  bad_edgedata("occneg", EdgeData(), det, {"occneg/detectors.xml", "'occupancy'", ">= 0"});
  // A device in place of an output: refused, not read without end.
  WriteSumoDir(box, "device", Bridge(), "");
  fs::remove(box.dir / "device/edgedata.xml");
  fs::create_symlink("/dev/zero", box.dir / "device/edgedata.xml");
  ++dirs;
  ExpectBadInput(box, "sumo convert --sumo-dir device --out cv", {"device/edgedata.xml", "the input size limit"}, dirs);
}

BOOST_AUTO_TEST_CASE(sdpa_dimensions) {
  Sandbox box;
  WriteText(box.dir / "ok.dat-s", "2\n1\n2\n1 1\n0 1 1 2 -1\n1 1 1 1 1\n2 1 2 2 1\n");
  CliResult r = box.Run("sdp ok.dat-s");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out << r.err);
  int files = 1;
  auto bad = [&](const std::string& name, const std::string& text, std::initializer_list<const char*> parts) {
    WriteText(box.dir / name, text);
    ++files;
    ExpectBadInput(box, "sdp " + name, parts, files);
  };
  const std::string entries = "0 1 1 2 -1\n1 1 1 1 1\n2 1 2 2 1\n";
  // UBSan before: -LONG_MIN.
  bad("longmin.dat-s", "2\n1\n-9223372036854775808\n1 1\n" + entries, {"longmin.dat-s:3:", "block size 1"});
  // 7.8 GB and 48 s before.
  bad("nblocks.dat-s", "2\n1000000000\n2\n1 1\n" + entries, {"nblocks.dat-s:2:", "number of blocks", "1000000000"});
  // std::bad_alloc (exit 1) before.
  bad("block1e9.dat-s", "2\n1\n1000000000\n1 1\n" + entries, {"block1e9.dat-s:3:", "block size 1", "1000000000"});
  bad("blockneg1e9.dat-s", "2\n1\n-1000000000\n1 1\n" + entries, {"blockneg1e9.dat-s:3:", "block size 1"});
  bad("m1e9.dat-s", "1000000000\n1\n2\n1 1\n" + entries, {"m1e9.dat-s:1:", "number of variables m", "1000000000"});
  bad("m1e15.dat-s", "1000000000000000\n1\n2\n1 1\n" + entries, {"m1e15.dat-s:1:", "number of variables m"});
  // Truncated to 2 and solved (exit 0) before.
  bad("trunc.dat-s", "2\n1\n4294967298\n1 1\n" + entries, {"trunc.dat-s:3:", "block size 1", "4294967298"});
  bad("sum.dat-s", "2\n3\n20 20 20\n1 1\n" + entries, {"sum.dat-s:3:", "block sizes adding up to at most"});
  // A block of 200000 whose every row is in an entry (a 2.6 MB file), but whose dense
  // workspace (26 x 2e5^2 doubles) fits in no machine's memory.
  std::string diagonal;
  for (int i = 1; i <= 200000; ++i) diagonal += "0 1 " + std::to_string(i) + " " + std::to_string(i) + " 1\n";
  bad("memory.dat-s", "2\n1\n200000\n1 1\n" + entries + diagonal,
      {"memory.dat-s", "fits in this machine's memory"});
  // Read without bound before.
  r = box.Run("sdp /dev/zero");
  BOOST_TEST(r.exit_code == 2, r.err);
  BOOST_TEST(rampart::testing::Contains(r.err, "/dev/zero:0: expected at most 268435456 bytes"), r.err);
  r = box.Run("sdp .");
  BOOST_TEST(r.exit_code == 2, r.err);
  BOOST_TEST(rampart::testing::Contains(r.err, ".:0: expected a readable file, got a directory"), r.err);
}

BOOST_AUTO_TEST_SUITE_END()
