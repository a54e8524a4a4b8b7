// Scenario files, the embedded default, profiles, sensors and the simulator.
#include "rampart/model/scenario.h"

#include <unistd.h>

#include <boost/test/unit_test.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/simulator.h"
#include "../scratch_dir.h"

namespace rm = rampart::model;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Parses the default JSON after `edit`; returns the error message ("" if none).
template <class Edit>
std::string ErrorOf(Edit edit) {
  json j = json::parse(rm::DefaultScenarioJson());
  edit(j);
  try {
    rm::ParseScenario(j.dump(2), "bad.json");
  } catch (const rampart::InputError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

using rampart::testing::ScratchDir;

/// What building the input profile of the scenario file `path` is refused with (the case
/// fails when it is accepted).
std::string InputProfileError(const fs::path& path) {
  try {
    rm::LoadScenario(path.string()).BuildInputProfile();
  } catch (const rampart::InputError& e) {
    return e.what();
  }
  BOOST_FAIL("input profile of " << path << " accepted");
  return "";
}

}  // namespace

BOOST_AUTO_TEST_SUITE(scenario_test)

// Reference: the paper's section IV and docs/paper-notes.md section 1.
BOOST_AUTO_TEST_CASE(default_is_the_paper_case_study) {
  const rm::Scenario s = rm::DefaultScenario();
  BOOST_TEST(s.network.num_sections == 10);
  BOOST_TEST(s.network.NumStates() == 30);
  BOOST_TEST(s.network.NumInputs() == 22);
  BOOST_TEST(s.network.cell_length == 200.0);
  BOOST_TEST(s.network.time_step == 1.0);
  BOOST_TEST(s.network.fd.free_flow_speed == 28.8889);
  BOOST_TEST(s.network.fd.congestion_wave_speed == 6.6667);
  BOOST_TEST(s.network.fd.critical_density == 0.0249);
  BOOST_TEST(s.network.fd.jam_density == 0.1333);
  BOOST_TEST(s.steps == 3000);
  BOOST_TEST(s.noise_variance == 1e-3);
  BOOST_TEST(s.sensors.NumSensors() == 13);
  BOOST_TEST((s.split_ratio.array() == 0.1).all());
  BOOST_TEST((s.xi.array() == rm::DefaultXi(s.network)).all());
  const std::vector<int> expected = {1, 4, 9, 11, 13, 14, 16, 18, 20, 22, 25, 27, 29};
  BOOST_TEST(s.sensors.StateIndices(s.network) == expected, boost::test_tools::per_element());
  const Eigen::MatrixXd c = s.sensors.OutputMatrix(s.network);
  BOOST_TEST(c.rows() == 13);
  BOOST_TEST(c.cols() == 30);
  BOOST_TEST(c.sum() == 13.0);
  BOOST_TEST(s.sensors.UnmeasuredStates(s.network).size() == 17u);
  BOOST_TEST(s.warnings.size() == 1u);
  BOOST_TEST(Contains(s.warnings[0], "0.46 %"));
}

BOOST_AUTO_TEST_CASE(embedded_default_equals_the_example_file) {
  const char* src = std::getenv("RAMPART_SOURCE_DIR");
  BOOST_TEST_REQUIRE(src != nullptr);
  const fs::path file = fs::path(src) / "examples/paper_case_study/scenario.json";
  BOOST_TEST(ReadText(file) == rm::DefaultScenarioJson());
  const rm::Scenario s = rm::LoadScenario(file.string());
  BOOST_TEST(s.source == file.string());
  BOOST_TEST(s.name == "paper_case_study");
}

// The default case study has free flow, then a queue that forms at section 10 and
// travels upstream section by section, then recovers.
BOOST_AUTO_TEST_CASE(default_case_has_a_congestion_wave_travelling_upstream) {
  const rm::Scenario s = rm::DefaultScenario();
  const rm::Simulation sim = rm::Simulate(s);
  const rm::SimulationSummary sum = rm::Summarize(s, sim);
  BOOST_TEST(sim.states.cols() == 3001);
  BOOST_TEST(sim.measurements.rows() == 13);
  BOOST_TEST(sum.conservation_relative_error <= 1e-12);
  BOOST_TEST(sum.sections_ever_congested == 10);
  const auto& first = sum.first_congested_seconds;
  BOOST_TEST(first[9] > 300.0);  // free flow first
  for (int i = 0; i + 1 < 10; ++i)
    BOOST_TEST(first[i] > first[i + 1],
               "section " << i + 1 << " congested before section " << i + 2);
  // A queue: somewhere the density is well above critical.
  BOOST_TEST(sum.max_density_veh_per_m > 3 * s.network.fd.critical_density);
  // Recovered at the end.
  for (int i = 0; i < 10; ++i) BOOST_TEST(sim.states(i, 3000) < s.network.fd.critical_density);
  // Inside the box all the time.
  BOOST_TEST(sim.states.minCoeff() >= 0.0);
  BOOST_TEST(sim.states.maxCoeff() <= s.network.fd.jam_density);
}

BOOST_AUTO_TEST_CASE(seeded_and_reproducible) {
  rm::Scenario s = rm::DefaultScenario();
  s.steps = 500;
  const rm::Simulation a = rm::Simulate(s), b = rm::Simulate(s);
  BOOST_TEST((a.states - b.states).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST((a.measurements - b.measurements).cwiseAbs().maxCoeff() == 0.0);
  s.seed = 2;
  const rm::Simulation c = rm::Simulate(s);
  BOOST_TEST((a.inputs.u - c.inputs.u).cwiseAbs().maxCoeff() > 0.0);
  BOOST_TEST((a.noise - c.noise).cwiseAbs().maxCoeff() > 0.0);
  // y = C x + w exactly.
  const Eigen::MatrixXd cm = s.sensors.OutputMatrix(s.network);
  BOOST_TEST((cm * a.states + a.noise - a.measurements).cwiseAbs().maxCoeff() <= 1e-15);
}

// w ~ N(0, r I): sample moments over 13 x 30001 draws. The standard error of the
// variance is r sqrt(2 / 390013) = 0.0023 r; 2 % is > 8 standard errors.
BOOST_AUTO_TEST_CASE(noise_statistics) {
  rm::Scenario s = rm::DefaultScenario();
  rm::MeasurementModel m = s.BuildMeasurementModel();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(30), y(13), w(13);
  double sum = 0, sum2 = 0;
  const int draws = 30001;
  for (int k = 0; k < draws; ++k) {
    m.Measure(x, y, w);
    sum += w.sum();
    sum2 += w.squaredNorm();
  }
  const double count = 13.0 * draws;
  const double mean = sum / count, var = sum2 / count - mean * mean;
  BOOST_TEST(std::abs(mean) <= 5 * std::sqrt(1e-3 / count));
  BOOST_TEST(std::abs(var / 1e-3 - 1.0) <= 0.02);
}

BOOST_AUTO_TEST_CASE(profile_csv_round_trip) {
  rm::Scenario s = rm::DefaultScenario();
  s.steps = 400;
  const rm::InputProfile p = s.BuildInputProfile();
  BOOST_TEST(p.NumSteps() == 400);
  const ScratchDir scratch("scenario_csv");
  const fs::path& dir = scratch.dir;
  rm::WriteFileAtomically(dir / "profile.csv", rm::InputProfileToCsv(s.network, p));
  json j = json::parse(rm::DefaultScenarioJson());
  j["inputs"] = {{"csv", "profile.csv"}};
  j["steps"] = 400;
  rm::WriteFileAtomically(dir / "scenario.json", j.dump(2));
  const rm::Scenario t = rm::LoadScenario((dir / "scenario.json").string());
  BOOST_TEST(rm::ToString(t.input_source) == "csv");
  const rm::InputProfile q = t.BuildInputProfile();
  BOOST_TEST((p.u - q.u).cwiseAbs().maxCoeff() == 0.0);  // %.17g round-trips exactly
  BOOST_TEST((p.beta - q.beta).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST((p.xi - q.xi).cwiseAbs().maxCoeff() == 0.0);
  // Too few rows, a bad value, an unknown column.
  j["steps"] = 401;
  rm::WriteFileAtomically(dir / "scenario.json", j.dump(2));
  BOOST_TEST(Contains(InputProfileError(dir / "scenario.json"), "at least 401 data rows"));
  std::string text = rm::InputProfileToCsv(s.network, p);
  const size_t second_line = text.find('\n') + 1;
  const size_t comma = text.find(',', text.find(',', second_line) + 1);  // after step,time_s
  text.replace(comma + 1, text.find(',', comma + 1) - comma - 1, "NaN");
  rm::WriteFileAtomically(dir / "profile.csv", text);
  j["steps"] = 400;
  rm::WriteFileAtomically(dir / "scenario.json", j.dump(2));
  const std::string nan = InputProfileError(dir / "scenario.json");
  BOOST_TEST(Contains(nan, "f_in (line 2)"));
  BOOST_TEST(Contains(nan, "'NaN'"));
}

// A scenario with a CSV input file, made self-contained (what a gain file embeds): it
// parses without the file, from any folder, to the same profile; bad inline text is
// refused naming inputs.csv_text.
BOOST_AUTO_TEST_CASE(self_contained_json_needs_no_file) {
  rm::Scenario s = rm::DefaultScenario();
  s.steps = 200;
  const rm::InputProfile p = s.BuildInputProfile();
  BOOST_TEST(rm::SelfContainedJson(s) == s.json_text);  // generator inputs: unchanged
  const ScratchDir scratch("scenario_inline");
  rm::WriteFileAtomically(scratch.dir / "profile.csv", rm::InputProfileToCsv(s.network, p));
  json j = json::parse(rm::DefaultScenarioJson());
  j["inputs"] = {{"csv", "profile.csv"}};
  j["steps"] = 200;
  rm::WriteFileAtomically(scratch.dir / "scenario.json", j.dump(2));
  const rm::Scenario from_file = rm::LoadScenario((scratch.dir / "scenario.json").string());
  const std::string inline_json = rm::SelfContainedJson(from_file);
  fs::remove(scratch.dir / "profile.csv");
  const rm::Scenario again = rm::ParseScenario(inline_json, "gains.json: scenario", "/nonexistent");
  BOOST_TEST(rm::ToString(again.input_source) == "csv");
  BOOST_TEST(again.input_csv.empty());
  const rm::InputProfile q = again.BuildInputProfile();
  BOOST_TEST((p.u - q.u).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST((p.beta - q.beta).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST(rm::SelfContainedJson(again) == again.json_text);  // already self-contained
  json bad = json::parse(inline_json);
  bad["inputs"]["csv_text"] = "step,time_s,f_in\n0,0,nan\n";
  try {
    rm::ParseScenario(bad.dump(), "gains.json: scenario").BuildInputProfile();
    BOOST_FAIL("bad inline CSV accepted");
  } catch (const rampart::InputError& e) {
    BOOST_TEST(Contains(e.what(), "inputs.csv_text"));
  }
  bad["inputs"] = {{"csv_text", 3}};
  BOOST_TEST(Contains(ErrorOf([&](json& k) { k["inputs"] = bad["inputs"]; }), "inputs.csv_text"));
  BOOST_TEST(Contains(ErrorOf([](json& k) { k["inputs"]["csv_text"] = "x"; }), "exactly one of"));
}

BOOST_AUTO_TEST_CASE(bad_input_messages_name_file_and_field) {
  using rm::DefaultScenarioJson;
  std::string m;
  m = ErrorOf([](json& j) { j["network"].erase("cell_length_m"); });
  BOOST_TEST(Contains(m,
                      "bad.json: field 'network.cell_length_m': expected a required number, got "
                      "nothing (missing)"),
             m);
  m = ErrorOf([](json& j) { j["steps"] = "many"; });
  BOOST_TEST(Contains(m, "field 'steps': expected an integer, got the string \"many\""), m);
  m = ErrorOf([](json& j) { j["split_ratio"] = {0.1, 0.2}; });
  BOOST_TEST(
      Contains(
          m,
          "field 'split_ratio': expected an array of 10 numbers (one per off-ramp), got 2 entries"),
      m);
  m = ErrorOf([](json& j) { j["sensors"]["sections"] = {2, 5, 11}; });
  BOOST_TEST(Contains(m, "field 'sensors.sections[3]': expected a section number in 1..10, got 11"),
             m);
  m = ErrorOf([](json& j) { j["network"]["cell_length_m"] = -200; });
  BOOST_TEST(
      Contains(m, "field 'network.cell_length_m': expected a finite positive number, got -200"), m);
  m = ErrorOf([](json& j) { j["network"]["time_step_s"] = 10; });
  BOOST_TEST(Contains(m, "field 'network.time_step_s': expected the CFL condition v_f T / l <= 1"),
             m);
  m = ErrorOf([](json& j) { j["network"]["cell_lenght_m"] = 200; });
  BOOST_TEST(Contains(m, "field 'network.cell_lenght_m': expected one of the known fields"), m);
  m = ErrorOf([](json& j) { j["sensors"]["noise_variance"] = "NaN"; });
  BOOST_TEST(Contains(m, "field 'sensors.noise_variance': expected a finite number"), m);
  m = ErrorOf([](json& j) { j["split_ratio"] = 1.5; });
  BOOST_TEST(Contains(m, "field 'split_ratio': expected a split ratio in [0, 1], got 1.5"), m);
  m = ErrorOf([](json& j) { j["initial_state"]["sections_veh_per_m"] = 0.2; });
  BOOST_TEST(
      Contains(m, "field 'initial_state.sections_veh_per_m': expected densities in [0, rho_m]"), m);
  m = ErrorOf([](json& j) { j["inputs"] = json::object(); });
  BOOST_TEST(
      Contains(m, "field 'inputs': expected exactly one of 'generator', 'csv' or 'csv_text', got none"), m);
  // A bare NaN is not JSON: the message still names the field, line and column.
  std::string text = DefaultScenarioJson();
  const std::string key = "\"jam_density_veh_per_m\": 0.1333";
  text.replace(text.find(key), key.size(), "\"jam_density_veh_per_m\": NaN");
  try {
    rm::ParseScenario(text, "nan.json");
    BOOST_FAIL("NaN accepted");
  } catch (const rampart::InputError& e) {
    m = e.what();
    BOOST_TEST(Contains(m,
                        "nan.json: field 'jam_density_veh_per_m': expected a finite number (JSON "
                        "has no NaN or Infinity), got NaN at line"),
               m);
  }
  BOOST_CHECK_THROW(rm::LoadScenario("/nonexistent/scenario.json"), rampart::InputError);
}

BOOST_AUTO_TEST_CASE(lanes_are_carried) {
  json j = json::parse(rm::DefaultScenarioJson());
  j["network"]["lanes"] = {1, 1, 2, 2, 2, 1, 1, 1, 3, 1};
  const rm::Scenario s = rm::ParseScenario(j.dump(), "lanes.json");
  BOOST_TEST(s.network.Lanes(8) == 3);
  BOOST_TEST(s.network.JamDensity(8) == 3 * 0.1333, boost::test_tools::tolerance(1e-15));
  j["network"]["lanes"] = {1, 1, 0, 2, 2, 1, 1, 1, 3, 1};
  BOOST_CHECK_THROW(rm::ParseScenario(j.dump(), "lanes.json"), rampart::InputError);
}

BOOST_AUTO_TEST_CASE(atomic_directory_leaves_nothing_on_error) {
  const ScratchDir scratch("scenario_atomic");
  const fs::path& dir = scratch.dir;
  const fs::path out = dir / "out";
  BOOST_CHECK_THROW(rm::WriteDirectoryAtomically(out,
                                                 [](const fs::path& d) {
                                                   rm::WriteFileAtomically(d / "a.txt", "a");
                                                   throw rampart::InputError("x", "y", "z");
                                                 }),
                    rampart::InputError);
  BOOST_TEST(!fs::exists(out));
  BOOST_TEST(fs::is_empty(dir));
  rm::WriteDirectoryAtomically(
      out, [](const fs::path& d) { rm::WriteFileAtomically(d / "a.txt", "a"); });
  BOOST_TEST(ReadText(out / "a.txt") == "a");
}

BOOST_AUTO_TEST_SUITE_END()
