// `rampart simulate` and `rampart demo` through the program itself (RAMPART_CLI):
// outputs, reproducibility, and every bad-input class (exit 2, message, no output).
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_sandbox.h"
#include "rampart/model/scenario.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

using rampart::testing::Contains;
using rampart::testing::ReadText;
using rampart::testing::Sandbox;
using rampart::testing::WriteText;
using RunResult = rampart::testing::CliResult;

int CountNewlines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// Writes the default scenario after `edit` as bad.json, runs simulate on it and checks
// exit 2, the message and that no output (nor a partial one) is left.
template <class Edit>
void ExpectBadInput(Edit edit, const std::string& message) {
  Sandbox box;
  json j = json::parse(rampart::model::DefaultScenarioJson());
  edit(j);
  WriteText(box.dir / "bad.json", j.dump(2));
  const RunResult r = box.Run("simulate --scenario bad.json --out out --steps 50");
  BOOST_TEST(r.exit_code == 2, "exit " << r.exit_code << " stderr: " << r.err);
  BOOST_TEST(Contains(r.err, message), "stderr: " << r.err);
  BOOST_TEST(!fs::exists(box.dir / "out"));
  BOOST_TEST(box.Entries() == 1);  // bad.json only
}

}  // namespace

BOOST_AUTO_TEST_SUITE(simulate_test)

BOOST_AUTO_TEST_CASE(writes_plottable_outputs) {
  Sandbox box;
  const RunResult r = RunOk(box, "simulate --steps 200 --out out");
  const std::string states = ReadText(box.dir / "out/states.csv");
  BOOST_TEST(CountNewlines(states) == 202);  // header + x[0..200]
  BOOST_TEST(states.rfind("step,time_s,rho_1,", 0) == 0u);
  BOOST_TEST(Contains(states.substr(0, states.find('\n')), ",rhocheck_10"));
  const std::string meas = ReadText(box.dir / "out/measurements.csv");
  BOOST_TEST(CountNewlines(meas) == 202);
  BOOST_TEST(meas.rfind("step,time_s,y1_section_2,y2_section_5,y3_section_10,y4_on_ramp_2", 0) ==
             0u);
  const std::string inputs = ReadText(box.dir / "out/inputs.csv");
  BOOST_TEST(CountNewlines(inputs) == 201);  // header + u[0..199]
  BOOST_TEST(inputs.rfind("step,time_s,f_in,f_out,fhat_1,", 0) == 0u);
  const json summary = json::parse(ReadText(box.dir / "out/summary.json"));
  BOOST_TEST(summary["steps"].get<int>() == 200);
  BOOST_TEST(summary["num_sensors"].get<int>() == 13);
  BOOST_TEST(summary["conservation_relative_error"].get<double>() <= 1e-12);
  BOOST_TEST(summary["warnings"].size() == 1u);
  // The warning goes to stderr once.
  size_t count = 0;
  for (size_t p = r.err.find("warning:"); p != std::string::npos; p = r.err.find("warning:", p + 1))
    ++count;
  BOOST_TEST(count == 1u);
  BOOST_TEST(box.Entries() == 1);  // out only, no temporary leftovers
}

BOOST_AUTO_TEST_CASE(seeded_runs_are_reproducible) {
  Sandbox box;
  BOOST_TEST_REQUIRE(box.Run("simulate --steps 100 --seed 5 --out a").exit_code == 0);
  BOOST_TEST_REQUIRE(box.Run("simulate --steps 100 --seed 5 --out b").exit_code == 0);
  BOOST_TEST_REQUIRE(box.Run("simulate --steps 100 --seed 6 --out c").exit_code == 0);
  BOOST_TEST(ReadText(box.dir / "a/measurements.csv") == ReadText(box.dir / "b/measurements.csv"));
  BOOST_TEST(ReadText(box.dir / "a/states.csv") == ReadText(box.dir / "b/states.csv"));
  BOOST_TEST(ReadText(box.dir / "a/inputs.csv") != ReadText(box.dir / "c/inputs.csv"));
  // The example file gives the same run as the embedded default.
  const char* src = std::getenv("RAMPART_SOURCE_DIR");
  BOOST_TEST_REQUIRE(src != nullptr);
  const std::string file = (fs::path(src) / "examples/paper_case_study/scenario.json").string();
  BOOST_TEST_REQUIRE(
      box.Run("simulate --scenario '" + file + "' --steps 100 --seed 5 --out d").exit_code == 0);
  BOOST_TEST(ReadText(box.dir / "a/states.csv") == ReadText(box.dir / "d/states.csv"));
}

BOOST_AUTO_TEST_CASE(bad_input_missing_field) {
  ExpectBadInput([](json& j) { j["network"].erase("jam_density_veh_per_m"); },
                 "bad.json: field 'network.jam_density_veh_per_m': expected a required number, "
                 "got nothing (missing)");
}
BOOST_AUTO_TEST_CASE(bad_input_wrong_type) {
  ExpectBadInput(
      [](json& j) { j["network"]["num_sections"] = "ten"; },
      "bad.json: field 'network.num_sections': expected an integer, got the string \"ten\"");
}
BOOST_AUTO_TEST_CASE(bad_input_wrong_length) {
  ExpectBadInput(
      [](json& j) {
        j["initial_state"]["sections_veh_per_m"] = {0.01, 0.02};
      },
      "bad.json: field 'initial_state.sections_veh_per_m': expected an array of 10 "
      "numbers (one per section), got 2 entries");
}
BOOST_AUTO_TEST_CASE(bad_input_unknown_sensor_index) {
  ExpectBadInput(
      [](json& j) {
        j["sensors"]["on_ramps"] = {2, 4, 12};
      },
      "bad.json: field 'sensors.on_ramps[3]': expected a on-ramp number in 1..10, got 12");
}
BOOST_AUTO_TEST_CASE(bad_input_negative_length) {
  ExpectBadInput(
      [](json& j) { j["network"]["cell_length_m"] = -200.0; },
      "bad.json: field 'network.cell_length_m': expected a finite positive number, got -200");
}
BOOST_AUTO_TEST_CASE(bad_input_cfl_violated) {
  ExpectBadInput([](json& j) { j["network"]["cell_length_m"] = 20.0; },
                 "bad.json: field 'network.time_step_s': expected the CFL condition v_f T / l <= 1 "
                 "(paper section II), got v_f T / l = 28.8889 * 1 / 20 = 1.44444");
}
BOOST_AUTO_TEST_CASE(bad_input_unknown_field) {
  ExpectBadInput([](json& j) { j["stpes"] = 10; },
                 "bad.json: field 'stpes': expected one of the known fields");
}

BOOST_AUTO_TEST_CASE(bad_input_nan) {
  Sandbox box;
  std::string text = rampart::model::DefaultScenarioJson();
  const std::string key = "\"noise_variance\": 0.001";
  text.replace(text.find(key), key.size(), "\"noise_variance\": NaN");
  WriteText(box.dir / "bad.json", text);
  const RunResult r = box.Run("simulate --scenario bad.json --out out");
  BOOST_TEST(r.exit_code == 2);
  BOOST_TEST(Contains(r.err,
                      "bad.json: field 'noise_variance': expected a finite number (JSON has "
                      "no NaN or Infinity), got NaN at line"),
             r.err);
  BOOST_TEST(!fs::exists(box.dir / "out"));
  BOOST_TEST(box.Entries() == 1);
}

BOOST_AUTO_TEST_CASE(bad_input_files_and_options) {
  Sandbox box;
  RunResult r = box.Run("simulate --scenario missing.json --out out");
  BOOST_TEST(r.exit_code == 2);
  BOOST_TEST(Contains(r.err, "missing.json: expected a readable scenario file (JSON)"), r.err);
  r = box.Run("simulate --steps 0 --out out");
  BOOST_TEST(r.exit_code == 2);
  r = box.Run("simulate --steps 10");  // --out is required
  BOOST_TEST(r.exit_code == 2);
  BOOST_TEST(Contains(r.err, "--out"), r.err);
  // A CSV profile shorter than the run.
  json j = json::parse(rampart::model::DefaultScenarioJson());
  j["inputs"] = {{"csv", "profile.csv"}};
  WriteText(box.dir / "csv.json", j.dump());
  WriteText(box.dir / "profile.csv",
            "f_in,f_out,fhat_1,fhat_2,fhat_3,fhat_4,fhat_5,fhat_6,fhat_7,fhat_8,fhat_9,fhat_10,"
            "fcheck_1,fcheck_2,fcheck_3,fcheck_4,fcheck_5,fcheck_6,fcheck_7,fcheck_8,fcheck_9,"
            "fcheck_10\n0.4,0.7,0.05,0.05,0.05,0.05,0.05,0.05,0.05,0.05,0.05,0.05,0.5,0.5,0.5,"
            "0.5,0.5,0.5,0.5,0.5,0.5,0.5\n");
  r = box.Run("simulate --scenario csv.json --out out --steps 5");
  BOOST_TEST(r.exit_code == 2);
  BOOST_TEST(Contains(r.err, "profile.csv: field 'rows': expected at least 5 data rows"), r.err);
  r = box.Run("simulate --scenario csv.json --out out --steps 1");
  BOOST_TEST(r.exit_code == 0, r.err);
  fs::remove_all(box.dir / "out");
  // An existing output is left untouched by a failing run.
  fs::create_directory(box.dir / "keep");
  WriteText(box.dir / "keep/old.txt", "old");
  r = box.Run("simulate --scenario missing.json --out keep");
  BOOST_TEST(r.exit_code == 2);
  BOOST_TEST(ReadText(box.dir / "keep/old.txt") == "old");
}

// main.cc registers only the subcommand named by the first argument (start-up time) and
// all of them for `--help` or an unknown name; every name must still reach its own help.
BOOST_AUTO_TEST_CASE(every_subcommand_answers_its_own_help) {
  Sandbox box;
  const RunResult all = box.Run("--help");
  BOOST_TEST_REQUIRE(all.exit_code == 0, all.err);
  std::vector<std::string> listed;
  const size_t section = all.out.find("Subcommands:\n");
  BOOST_TEST_REQUIRE(section != std::string::npos, all.out);
  std::istringstream lines(all.out.substr(section + 13));
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("  ", 0) == 0 && line.size() > 2 && line[2] != ' ') {
      listed.push_back(line.substr(2, line.find(' ', 2) - 2));
    }
  }
  const std::vector<std::string> expected = {
      "simulate", "scenario", "demo",   "sdp",         "calibrate", "sumo",
      "import",   "estimate", "design", "certify",     "check-gains", "lipschitz",
      "verify",   "compare",  "sweep",  "layout",      "tune-observer"};
  BOOST_TEST(listed == expected, boost::test_tools::per_element());
  for (const std::string& name : listed) {
    const RunResult r = box.Run(name + " --help");
    BOOST_TEST(r.exit_code == 0, name << ": " << r.err);
    BOOST_TEST(Contains(r.out, " " + name + " [OPTIONS]"), name << ": " << r.out);
  }
  const RunResult misspelt = box.Run("simulat --steps 3");
  BOOST_TEST(misspelt.exit_code == 2);
  BOOST_TEST(Contains(misspelt.err, "A subcommand is required"), misspelt.err);
}

BOOST_AUTO_TEST_CASE(help_and_demo) {
  Sandbox box;
  RunResult r = box.Run("simulate --help");
  BOOST_TEST(r.exit_code == 0);
  BOOST_TEST(Contains(r.out, "--scenario"));
  r = box.Run("demo --help");
  BOOST_TEST(r.exit_code == 0);
  BOOST_TEST(Contains(r.out, "--out"));
  r = box.Run("demo --out demo");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(Contains(r.out, "Simulate the ACTM"));
  BOOST_TEST(Contains(r.out, "congestion first appears in section 10"));
  BOOST_TEST(fs::exists(box.dir / "demo/simulation/states.csv"));
  BOOST_TEST(CountNewlines(ReadText(box.dir / "demo/simulation/states.csv")) == 3002);
  // The estimation table's observer is the design weighted by the training run.
  BOOST_TEST(Contains(r.out, "certified observer, weighted"), r.out);
  BOOST_TEST(fs::exists(box.dir / "demo/gains_weighted.json"));
}

BOOST_AUTO_TEST_SUITE_END()
