// Regression tests for the hostile-input campaign (output paths that deleted user data,
// parser exceptions that leaked as exit 1, silently accepted input, allocation before
// validation, partial outputs): every case exits 2 naming the file and the field or
// the limit, and leaves the user's files and the sandbox as they were
// (docs/file-formats.md "Limits and output paths").
#include <boost/test/unit_test.hpp>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_sandbox.h"
#include "cli/small_gains.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using rampart::testing::CliResult;
using rampart::testing::Contains;
using rampart::testing::kSmallScenario;
using rampart::testing::ReadText;
using rampart::testing::Sandbox;
using rampart::testing::WriteSmallScenario;
using rampart::testing::WriteText;

namespace {

/// Runs `args`, expects exit 2 and every `parts` in stderr.
void ExpectRefused(const Sandbox& box, const std::string& args, std::initializer_list<const char*> parts) {
  const CliResult r = box.Run(args);
  BOOST_TEST(r.exit_code == 2, args << ": exit " << r.exit_code << "\nstderr: " << r.err);
  for (const char* part : parts) BOOST_TEST(Contains(r.err, part), args << ": stderr lacks '" << part << "': " << r.err);
}

/// None of `names` exists in the sandbox (a refused command left nothing behind).
void ExpectAbsent(const Sandbox& box, std::initializer_list<const char*> names) {
  for (const char* name : names) BOOST_TEST(!box.Exists(name), name << " left behind");
}

/// Writes `text` as the region file `name` and expects `lipschitz` on small.json to refuse it
/// with every `parts` in stderr.
void ExpectRegionRefused(const Sandbox& box, const std::string& name, const std::string& text,
                         std::initializer_list<const char*> parts) {
  WriteText(box.dir / name, text);
  ExpectRefused(box, "lipschitz --scenario small.json --region " + name, parts);
}

/// The small scenario after `edit`, written as `name`.
template <class Edit>
void WriteEditedScenario(const Sandbox& box, const std::string& name, Edit edit) {
  json j = json::parse(kSmallScenario);
  edit(j);
  WriteText(box.dir / name, j.dump(1));
}

}  // namespace

BOOST_AUTO_TEST_SUITE(hostile_input_test)

BOOST_AUTO_TEST_CASE(out_never_deletes_user_files) {
  Sandbox box;
  // `--out t/m/` on a folder with the user's file: refused, the file stays (it was deleted).
  fs::create_directories(box.dir / "t/m");
  WriteText(box.dir / "t/m/keep", "keep");
  ExpectRefused(box, "simulate --steps 20 --out t/m/", {"t/m", "did not write"});
  BOOST_TEST(ReadText(box.dir / "t/m/keep") == "keep");
  // `--out .` in a folder with the user's file (it was emptied).
  WriteText(box.dir / "precious", "mine");
  ExpectRefused(box, "simulate --steps 20 --out .", {"--out", "the working directory"});
  ExpectRefused(box, "simulate --steps 20 --out ..", {"a directory holding the working directory"});
  ExpectRefused(box, "simulate --steps 20 --out /", {"the root directory"});
  if (const char* home = std::getenv("HOME"); home != nullptr && fs::path(home) != "/" && fs::is_directory(home))
    ExpectRefused(box, "simulate --steps 20 --out \"$HOME\"", {"home directory"});
  ExpectRefused(box, "simulate --steps 20 --out ''", {"--out", "an empty path"});
  BOOST_TEST(ReadText(box.dir / "precious") == "mine");
  // A user's folder (it was replaced silently).
  fs::create_directories(box.dir / "userdir");
  WriteText(box.dir / "userdir/thesis.tex", "\\documentclass{article}");
  ExpectRefused(box, "simulate --steps 20 --out userdir", {"userdir", "rampart did not write", ".rampart-manifest"});
  BOOST_TEST(ReadText(box.dir / "userdir/thesis.tex") == "\\documentclass{article}");
  // What rampart wrote itself it may replace, with or without a trailing '/'; once the
  // user adds a file there, it may not.
  CliResult r = RunOk(box, "simulate --steps 20 --out sim/");
  BOOST_TEST(fs::exists(box.dir / "sim/.rampart-manifest"));
  r = box.Run("simulate --steps 30 --out sim");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  WriteText(box.dir / "sim/notes.txt", "mine");
  ExpectRefused(box, "simulate --steps 20 --out sim", {"sim", "'notes.txt', which rampart did not write"});
  BOOST_TEST(ReadText(box.dir / "sim/notes.txt") == "mine");
  BOOST_TEST(box.Entries() == 4);  // t, precious, userdir, sim and nothing left over
}

BOOST_AUTO_TEST_CASE(parser_errors_exit_2_with_the_field) {
  Sandbox box;
  // A number that overflows a double, a type error, a duplicate key.
  WriteText(box.dir / "overflow.json", std::string(kSmallScenario).replace(std::string(kSmallScenario).find("\"seed\": 1"), 9, "\"seed\": 1e999"));
  ExpectRefused(box, "simulate --scenario overflow.json --out o", {"overflow.json", "field 'seed'", "range of a double"});
  WriteEditedScenario(box, "type.json", [](json& j) { j["seed"] = true; });
  ExpectRefused(box, "simulate --scenario type.json --out o", {"type.json", "field 'seed'", "expected an integer, got true"});
  WriteText(box.dir / "dup.json", std::string(kSmallScenario).replace(std::string(kSmallScenario).find("\"seed\": 1"), 9, "\"seed\": 1, \"seed\": 2"));
  ExpectRefused(box, "simulate --scenario dup.json --out o", {"dup.json", "field 'seed'", "each key once", "'seed' twice"});
  // 20 MB of '[': refused at the depth limit, not parsed for minutes.
  WriteText(box.dir / "deep.json", std::string(20'000'000, '['));
  ExpectRefused(box, "simulate --scenario deep.json --out o", {"deep.json", "depth limit"});
  // A sensor number beyond 64 bits (it leaked "failure: stoi").
  WriteSmallScenario(box);
  ExpectRefused(box, "design --scenario small.json --sensors s99999999999999999999 --out g.json",
                {"--sensors", "s99999999999999999999", "a section in 1..3"});
  // The same overflow in a region file (it leaked a json.exception with exit 1).
  ExpectRegionRefused(box, "region_overflow.json", R"({"upper": 1e999})",
                      {"region_overflow.json", "field 'upper'", "range of a double"});
  ExpectAbsent(box, {"o", "g.json"});
}

BOOST_AUTO_TEST_CASE(absurd_values_refused_with_the_limit) {
  Sandbox box;
  WriteSmallScenario(box);
  // steps = 1e8 was inside the documented range and failed with bad_alloc.
  WriteEditedScenario(box, "long.json", [](json& j) { j["steps"] = 100000000; });
  ExpectRefused(box, "simulate --scenario long.json --out o", {"long.json", "field 'steps'", "horizon limit"});
  ExpectRefused(box, "simulate --scenario small.json --steps 100000000 --out o", {"--steps", "horizon limit"});
  // f_in = 1e308 in an input profile.
  CliResult r = RunOk(box, "simulate --scenario small.json --steps 10 --out sim --quiet");
  std::string inputs = ReadText(box.dir / "sim/inputs.csv");
  const size_t row = inputs.find('\n') + 1;
  const size_t f_in = inputs.find(',', inputs.find(',', row) + 1) + 1;
  inputs.replace(f_in, inputs.find(',', f_in) - f_in, "1e308");
  WriteText(box.dir / "huge_inputs.csv", inputs);
  WriteEditedScenario(box, "huge.json", [](json& j) {
    j["inputs"] = {{"csv", "huge_inputs.csv"}};
    j["steps"] = 10;
  });
  ExpectRefused(box, "simulate --scenario huge.json --out o", {"huge_inputs.csv", "f_in (step 1)", "flow limit"});
  // A measurement time stamp far beyond any horizon (it allocated 11 GB).
  WriteText(box.dir / "far.csv",
            "time_s,section_1,section_3,on_ramp_1,off_ramp_1\n0,0.01,0.01,0.01,0.01\n1,0.01,0.01,0.01,0.01\n"
            "100000000,0.01,0.01,0.01,0.01\n");
  ExpectRefused(box, "estimate --scenario small.json --filter ukf --measurements far.csv --out est",
                {"far.csv", "line 4, column 'time_s'", "a time within the horizon limit"});
  // A shifted step column in a truth file (it was accepted silently).
  std::string states = ReadText(box.dir / "sim/states.csv");
  states.replace(states.find('\n') + 1, 1, "7");
  WriteText(box.dir / "shifted.csv", states);
  ExpectRefused(box, "estimate --scenario small.json --filter ukf --measurements sim/measurements.csv --truth shifted.csv --out est",
                {"shifted.csv", "line 2, column 'step'", "expected step 0 (time_s / T), got 7"});
  // Region files: an unknown key (a typo), a bound of 1e300.
  ExpectRegionRefused(box, "typo.json", R"({"uppr": 0.02})", {"typo.json", "field 'uppr'", "known fields"});
  ExpectRegionRefused(box, "wide.json", R"({"upper": {"sections": 1e300}})",
                      {"wide.json", "field 'upper.sections'", "a density in [0, rho_m]"});
  // A diagram override of `import sumo` that is 0, negative, NaN or infinite (0 and
  // negative values were read as "unset" and calibrated silently).
  WriteText(box.dir / "net.net.xml", "<net/>");
  ExpectRefused(box, "import sumo --net net.net.xml --free-flow-speed 0 --out o",
                {"--free-flow-speed", "a positive finite number in m/s", "got 0"});
  ExpectRefused(box, "import sumo --net net.net.xml --capacity -0.5 --out o", {"--capacity", "got -0.5"});
  ExpectRefused(box, "import sumo --net net.net.xml --congestion-wave-speed nan --out o",
                {"--congestion-wave-speed", "got nan"});
  ExpectRefused(box, "import sumo --net net.net.xml --free-flow-speed inf --out o", {"--free-flow-speed", "got inf"});
  ExpectAbsent(box, {"o", "est"});
}

BOOST_AUTO_TEST_CASE(outputs_checked_up_front_and_all_or_nothing) {
  Sandbox box;
  WriteSmallScenario(box);
  const std::string design = "design --scenario small.json --formulation multiplier --region uncongested";
  // The .mat over the JSON gain file (it silently overwrote it), a directory as .mat (it
  // wrote g.json, then failed), '.', a trailing '/', a missing folder: refused before the solve.
  ExpectRefused(box, design + " --out g.json --mat g.json", {"g.json", "--mat different from --out"});
  fs::create_directory(box.dir / "matdir");
  ExpectRefused(box, design + " --out g.json --mat matdir", {"matdir", "--mat", "an existing directory"});
  ExpectRefused(box, design + " --out .", {"--out", "a directory"});
  ExpectRefused(box, design + " --out g/", {"g/", "a path ending in '/'"});
  ExpectRefused(box, design + " --out no/such/g.json", {"missing parent directory"});
  BOOST_TEST(!box.Exists("g.json"));
  // Both written together when certified.
  CliResult r = RunOk(box, design + " --out g.json --mat g.mat");
  BOOST_TEST(box.Exists("g.json"));
  BOOST_TEST(box.Exists("g.mat"));
  BOOST_TEST(box.Entries() == 4);  // small.json, matdir, g.json, g.mat: no temporary left
  // A --json report path is checked before the runs.
  ExpectRefused(box, "verify --gains g.json --runs 1 --steps 10 --json matdir", {"--json", "an existing directory"});
  // Gain files: a number that overflows, a type error, a duplicate key (they leaked
  // json.exception messages with exit 1, or the last key won).
  std::string g = ReadText(box.dir / "g.json");
  const size_t mu = g.find("\"mu\": ");
  BOOST_TEST_REQUIRE(mu != std::string::npos);
  WriteText(box.dir / "overflow.json", std::string(g).insert(mu + 6, "1e999, \"mu_was\": "));
  ExpectRefused(box, "check-gains overflow.json", {"overflow.json", "field 'mu'", "range of a double"});
  WriteText(box.dir / "dup.json", std::string(g).insert(mu, "\"mu\": 0.5, "));
  ExpectRefused(box, "check-gains dup.json", {"dup.json", "field 'mu'", "'mu' twice"});
  json edited = json::parse(g);
  edited["gamma_certified"] = 1;
  WriteText(box.dir / "type.json", edited.dump(1));
  ExpectRefused(box, "check-gains type.json", {"type.json", "gamma_certified", "true or false"});
}

BOOST_AUTO_TEST_CASE(calibrate_leaves_nothing_on_failure) {
  Sandbox box;
  // Negative, absurd and header-only samples: exit 2 and no out/ (it left fit.png, fit.json).
  WriteText(box.dir / "negative.csv", "density_veh_per_m,flow_veh_per_s\n0.01,0.2\n-0.02,0.3\n");
  ExpectRefused(box, "calibrate --data negative.csv --out cal", {"negative.csv", "line 3", "density_veh_per_m", "sample limit"});
  WriteText(box.dir / "absurd.csv", "density_veh_per_m,flow_veh_per_s\n0.01,1e300\n");
  ExpectRefused(box, "calibrate --data absurd.csv --out cal", {"absurd.csv", "line 2", "flow_veh_per_s", "sample limit"});
  WriteText(box.dir / "header.csv", "density_veh_per_m,flow_veh_per_s\n");
  ExpectRefused(box, "calibrate --data header.csv --out cal", {"header.csv", "at least one sample row"});
  // Data that cannot be fitted: exit 1, and still nothing written.
  WriteText(box.dir / "few.csv", "density_veh_per_m,flow_veh_per_s\n0.01,0.2\n0.02,0.4\n");
  const CliResult r = box.Run("calibrate --data few.csv --out cal");
  BOOST_TEST(r.exit_code == 1, r.err);
  BOOST_TEST(Contains(r.err, "nothing written"), r.err);
  BOOST_TEST(!box.Exists("cal"));
  BOOST_TEST(box.Entries() == 4);
}

BOOST_AUTO_TEST_SUITE_END()
