// Exit codes of `rampart lipschitz`, `verify`, `estimate`, `sumo`, `calibrate` and
// `compare` through the program itself (RAMPART_CLI; README.md, include/rampart/cli/
// exit_codes.h): 0 on a good small run, 2 on bad input with a message naming the file
// or field and no output left behind (not even a partial one), 3 for an unsound gamma,
// 4 when verify finds a violation, 1 when calibrate cannot fit. Every run is small
// (a 3-section network, short horizons, few runs): the suite takes a few seconds.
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
using rampart::testing::ExpectBadInput;
using rampart::testing::ReadText;
using rampart::testing::Sandbox;
using rampart::testing::WriteText;
using rampart::testing::kSmallScenario;
using rampart::testing::MakeGains;
using rampart::testing::WriteEditedGains;
using rampart::testing::WriteSmallScenario;

namespace {

/// Offset where 1-based line `line` of `text` starts.
size_t LineStart(const std::string& text, int line) {
  size_t p = 0;
  for (int i = 1; i < line; ++i) p = text.find('\n', p) + 1;
  return p;
}

/// `text` with the cell of 1-based line `line`, 0-based column `column` replaced.
std::string ReplaceCell(const std::string& text, int line, int column, const std::string& value) {
  size_t begin = LineStart(text, line);
  for (int c = 0; c < column; ++c) begin = text.find(',', begin) + 1;
  const size_t end = text.find_first_of(",\n", begin);
  return text.substr(0, begin) + value + text.substr(end);
}

bool HasProgram(const std::string& name) {
  return std::system(("command -v " + name + " > /dev/null 2>&1").c_str()) == 0;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(cli_exit_codes_test)

BOOST_AUTO_TEST_CASE(lipschitz) {
  Sandbox box;
  WriteSmallScenario(box);
  const std::string quick = " --samples 200 --local-starts 1 --local-evaluations 50";
  CliResult r = RunOk(box, "lipschitz --scenario small.json --region uncongested --json l.json" + quick);
  BOOST_TEST(box.Exists("l.json"));
  fs::remove(box.dir / "l.json");
  // gamma = 0.01 is below the sampled lower bound on the full box: unsound, exit 3.
  r = box.Run("lipschitz --scenario small.json --region full --gamma 0.01" + quick);
  BOOST_TEST(r.exit_code == 3, r.out << r.err);
  // Bad input: exit 2, the option, file or field named, no l.json.
  ExpectBadInput(box, "lipschitz --scenario small.json --samples -5 --json l.json", {"--samples", "-5"}, 1);
  WriteText(box.dir / "broken.json", "{ not json");
  ExpectBadInput(box, "lipschitz --scenario broken.json --json l.json", {"broken.json", "line 1"}, 2);
  json j = json::parse(kSmallScenario);
  j["network"]["critical_density_veh_per_m"] = -1;
  WriteText(box.dir / "neg.json", j.dump());
  ExpectBadInput(box, "lipschitz --scenario neg.json --json l.json",
                 {"neg.json", "network.critical_density_veh_per_m"}, 3);
  ExpectBadInput(box, "lipschitz --scenario small.json --linear-part sideways --json l.json", {"--linear-part"}, 3);
}

BOOST_AUTO_TEST_CASE(verify) {
  Sandbox box;
  MakeGains(box);  // small.json, gains.json
  const std::string quick = " --runs 10 --steps 300 --threads 2";
  CliResult r = box.Run("verify --gains gains.json --json v.json" + quick);
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out << r.err);
  json v = json::parse(ReadText(box.dir / "v.json"));
  BOOST_TEST(v["violations"].get<int>() == 0);
  BOOST_TEST(v["covered_steps"].get<int>() > 0);
  BOOST_TEST(v["options"]["observer_projection"].get<std::string>() == "physical-box");
  fs::remove(box.dir / "v.json");
  // A false claim: the certified gain with mu / 10 and alpha = 0.5 (the demo's check):
  // exit 4, the report says VIOLATED and the JSON is still written. Measured when the
  // test was written: 1130 violations in 10 of 10 runs.
  WriteEditedGains(box, "claim.json", [](json& g) {
    g["mu0"] = g["mu0"].get<double>() * 1e-2;
    g["mu2"] = g["mu2"].get<double>() * 1e-2;
    g["mu"] = g["mu"].get<double>() * 0.1;
    g["alpha"] = 0.5;
  });
  // The load-time recheck refuses it (exit 3, no report); --allow-uncertified runs it.
  r = box.Run("verify --gains claim.json --json claim_report.json" + quick);
  BOOST_TEST(r.exit_code == 3, r.out << r.err);
  BOOST_TEST(Contains(r.err, "refused"), r.err);
  BOOST_TEST(!box.Exists("claim_report.json"));
  r = box.Run("verify --gains claim.json --allow-uncertified --json claim_report.json" + quick);
  BOOST_TEST(r.exit_code == 4, r.out << r.err);
  BOOST_TEST(Contains(r.out, "VIOLATED"));
  BOOST_TEST_REQUIRE(box.Exists("claim_report.json"));
  v = json::parse(ReadText(box.dir / "claim_report.json"));
  BOOST_TEST(v["violations"].get<int>() > 0);
  BOOST_TEST(v["verdict"].get<std::string>() == "violated");
  // The paper's observer (no projection) is refuted too.
  r = box.Run("verify --gains claim.json --allow-uncertified --observer plain" + quick);
  BOOST_TEST(r.exit_code == 4, r.out << r.err);
  fs::remove(box.dir / "claim_report.json");
  // small.json, gains.json, claim.json and nothing else.
  BOOST_TEST_REQUIRE(box.Entries() == 3);
  // Bad input: a NaN entry (JSON null), an impossible alpha, a bad option, a broken
  // and a missing file: exit 2 naming them, and no v.json.
  WriteEditedGains(box, "nan.json", [](json& g) { g["L"][0][0] = nullptr; });
  ExpectBadInput(box, "verify --gains nan.json --json v.json" + quick, {"nan.json", "L[1][1]", "finite"}, 4);
  WriteEditedGains(box, "alpha.json", [](json& g) { g["alpha"] = 1.5; });
  ExpectBadInput(box, "verify --gains alpha.json --json v.json" + quick, {"alpha.json", "alpha", "1.5"}, 5);
  ExpectBadInput(box, "verify --gains gains.json --runs -5 --json v.json", {"--runs", "-5"}, 5);
  ExpectBadInput(box, "verify --gains gains.json --observer sideways --json v.json", {"--observer"}, 5);
  WriteText(box.dir / "broken.json", "{ not json");
  ExpectBadInput(box, "verify --gains broken.json --json v.json", {"broken.json"}, 6);
  ExpectBadInput(box, "verify --gains missing.json --json v.json", {"missing.json"}, 6);
  // The componentwise bound (theorem C): only with --protocol and the plain observer.
  ExpectBadInput(box, "verify --gains gains.json --componentwise --json v.json", {"--componentwise", "--protocol"}, 6);
  ExpectBadInput(box, "verify --gains gains.json --protocol --componentwise --json v.json",
                 {"--componentwise", "--observer plain"}, 6);
  ExpectBadInput(box, "verify --gains gains.json --protocol --componentwise --observer plain --componentwise-window -1 --json v.json",
                 {"--componentwise-window"}, 6);
  r = box.Run("verify --gains gains.json --protocol --componentwise --observer plain --runs 2 --steps 100 --json cw.json");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out << r.err);
  BOOST_TEST(Contains(r.out, "componentwise bound"), r.out);
  v = json::parse(ReadText(box.dir / "cw.json"));
  BOOST_TEST(v["componentwise"]["violations"].get<int>() == 0);
  BOOST_TEST(v["componentwise"]["coverage_by_level"].size() == 6u);
  BOOST_TEST(v["componentwise"]["window_steps"].get<int>() == 10);
  fs::remove(box.dir / "cw.json");
  // The switched formulation has no local-gain form: refused, not ignored.
  ExpectBadInput(box, "certify --scenario small.json --formulation switched --gain-radius 0 --out sw.json",
                 {"--gain-radius", "switched"}, 6);
}

BOOST_AUTO_TEST_CASE(estimate) {
  Sandbox box;
  MakeGains(box);
  BOOST_TEST_REQUIRE(box.Run("simulate --scenario small.json --steps 60 --out sim").exit_code == 0);
  CliResult r = RunOk(box,
                      "estimate --gains gains.json --measurements sim/measurements.csv --inputs sim/inputs.csv "
                      "--truth sim/states.csv --out est --quiet");
  BOOST_TEST(box.Exists("est/estimates_observer.csv"));
  BOOST_TEST(box.Exists("est/estimates_ukf.csv"));
  const json summary = json::parse(ReadText(box.dir / "est/summary.json"));
  BOOST_TEST(summary["steps"].get<int>() == 60);
  fs::remove_all(box.dir / "est");
  const std::string meas = ReadText(box.dir / "sim/measurements.csv");
  // Rows out of time order (lines 3 and 4, steps 1 and 2, swapped): exit 2 naming the
  // file and the line.
  WriteText(box.dir / "order.csv", meas.substr(0, LineStart(meas, 3)) +
                                       meas.substr(LineStart(meas, 4), LineStart(meas, 5) - LineStart(meas, 4)) +
                                       meas.substr(LineStart(meas, 3), LineStart(meas, 4) - LineStart(meas, 3)) +
                                       meas.substr(LineStart(meas, 5)));
  ExpectBadInput(box, "estimate --gains gains.json --measurements order.csv --out est",
                 {"order.csv", "line 4", "increasing time"}, 4);
  // A non-numeric reading: the file, line and column are named.
  WriteText(box.dir / "word.csv", ReplaceCell(meas, 2, 2, "abc"));
  ExpectBadInput(box, "estimate --gains gains.json --measurements word.csv --out est",
                 {"word.csv", "line 2", "y1_section_1", "abc"}, 5);
  // A NaN input flow (inputs CSV line 5 = step 4 in 1-based messages) and a NaN
  // ground-truth density: exit 2. (A NaN reading in the measurements is a missing
  // reading, skipped and counted by design.)
  WriteText(box.dir / "inputs_nan.csv", ReplaceCell(ReadText(box.dir / "sim/inputs.csv"), 5, 2, "nan"));
  WriteText(box.dir / "states_nan.csv", ReplaceCell(ReadText(box.dir / "sim/states.csv"), 5, 2, "nan"));
  ExpectBadInput(box, "estimate --gains gains.json --measurements sim/measurements.csv --inputs inputs_nan.csv --out est",
                 {"inputs_nan.csv", "f_in (step 4)", "nan"}, 7);
  ExpectBadInput(box, "estimate --gains gains.json --measurements sim/measurements.csv --truth states_nan.csv --out est",
                 {"states_nan.csv", "line 5", "rho_1", "finite"}, 7);
  ExpectBadInput(box, "estimate --gains gains.json --measurements sim/measurements.csv --effective-vehicle-length -5 --out est",
                 {"--effective-vehicle-length"}, 7);
  ExpectBadInput(box, "estimate --measurements sim/measurements.csv --out est", {"--gains"}, 7);
  // Baselines on the same data, causal 10 s readings, the observer projected.
  r = box.Run(
      "estimate --gains gains.json --measurements sim/measurements.csv --inputs sim/inputs.csv "
      "--truth sim/states.csv --baselines --sensor-periods 10 --projection --enkf-ensemble-size 8 --out est");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(Contains(r.out, "adaptive smoothing"));
  BOOST_TEST(box.Exists("est/estimates_enkf.csv"));
  BOOST_TEST(json::parse(ReadText(box.dir / "est/summary.json"))["baselines"].size() == 8u);
  fs::remove_all(box.dir / "est");
  // An ensemble of one member, a period that is no multiple of T: exit 2, nothing written.
  ExpectBadInput(box,
                 "estimate --gains gains.json --measurements sim/measurements.csv --truth sim/states.csv "
                 "--baselines --enkf-ensemble-size 1 --out est",
                 {"ensemble size"}, 7);
  ExpectBadInput(box, "estimate --gains gains.json --measurements sim/measurements.csv --sensor-periods 2.5 --out est",
                 {"--sensor-periods[1]", "multiple"}, 7);
}

BOOST_AUTO_TEST_CASE(sumo) {
  Sandbox box;
  WriteSmallScenario(box);
  WriteText(box.dir / "broken.json", "{ not json");
  fs::create_directory(box.dir / "empty");
  // Bad input, whether SUMO is installed or not.
  ExpectBadInput(box, "sumo export --scenario small.json --steps 1 --out sx", {"--steps"}, 3);
  ExpectBadInput(box, "sumo export --scenario broken.json --out sx", {"broken.json"}, 3);
  ExpectBadInput(box, "sumo convert --sumo-dir nowhere --out cv", {"--sumo-dir", "nowhere"}, 3);
  ExpectBadInput(box, "sumo convert --sumo-dir empty --out cv", {"empty/bridge.json"}, 3);
  if (!HasProgram("netconvert")) {
    BOOST_TEST_MESSAGE("netconvert (Debian package sumo) is not installed: skipping sumo export and run");
    return;
  }
  CliResult r = RunOk(box, "sumo export --scenario small.json --steps 120 --out sx --quiet");
  BOOST_TEST(box.Exists("sx/sim.sumocfg"));
  BOOST_TEST(box.Exists("sx/bridge.json"));
  // An export that SUMO has not run: convert names the missing output file.
  ExpectBadInput(box, "sumo convert --sumo-dir sx --out cv", {"sx/", "expected a readable file"}, 4);
  if (!HasProgram("sumo")) {
    BOOST_TEST_MESSAGE("sumo is not installed: skipping sumo run");
    return;
  }
  r = box.Run("sumo run --scenario small.json --steps 120 --out sr --quiet");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(box.Exists("sr/measurements.csv"));
  BOOST_TEST(box.Exists("sr/states.csv"));
  // The SUMO outputs of that run convert on their own too.
  r = box.Run("sumo convert --sumo-dir sr/sumo --out cv --quiet");
  BOOST_TEST(r.exit_code == 0, r.err);
  BOOST_TEST(ReadText(box.dir / "cv/states.csv") == ReadText(box.dir / "sr/states.csv"));
  // A missing sumo program: exit 1 (a failure, not bad input), no output directory.
  r = box.Run("sumo run --scenario small.json --steps 120 --sumo /nonexistent/sumo --out sr2 --quiet");
  BOOST_TEST(r.exit_code == 1, r.err);
  BOOST_TEST(!box.Exists("sr2"));
}

BOOST_AUTO_TEST_CASE(calibrate) {
  Sandbox box;
  // Samples on the paper's triangle q = min(v_f rho, w_c (rho_m - rho)), 40 densities.
  std::string csv = "density_veh_per_m,flow_veh_per_s\n";
  for (int i = 0; i < 40; ++i) {
    const double rho = 0.1333 * (i + 0.5) / 40;
    csv += std::to_string(rho) + "," + std::to_string(std::min(28.8889 * rho, 6.6667 * (0.1333 - rho))) + "\n";
  }
  WriteText(box.dir / "fd.csv", csv);
  CliResult r = RunOk(box, "calibrate --data fd.csv --out cal --quiet");
  json fit = json::parse(ReadText(box.dir / "cal/fit.json"));
  BOOST_TEST(fit["num_dropped"].get<int>() == 0);
  // Exact data: the fitted v_f is the generating 28.8889 m/s to the CSV's 6 decimals.
  BOOST_TEST(std::abs(fit["network"]["free_flow_speed_m_per_s"].get<double>() - 28.8889) < 1e-2);
  fs::remove_all(box.dir / "cal");
  // A NaN flow is a missing sample (detectors drop out), documented as dropped and
  // counted, not an error: exit 0 with num_dropped = 1.
  const std::string nan_csv = ReplaceCell(csv, 8, 1, "nan");
  WriteText(box.dir / "nan.csv", nan_csv);
  r = box.Run("calibrate --data nan.csv --out cal --quiet");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  fit = json::parse(ReadText(box.dir / "cal/fit.json"));
  BOOST_TEST(fit["num_dropped"].get<int>() == 1);
  fs::remove_all(box.dir / "cal");
  // Malformed: a word where a number belongs, a missing density column, a bad option.
  WriteText(box.dir / "word.csv", ReplaceCell(csv, 8, 1, "abc"));
  ExpectBadInput(box, "calibrate --data word.csv --out cal", {"word.csv", "line 8", "flow_veh_per_s", "abc"}, 3);
  WriteText(box.dir / "header.csv", "rho,q\n0.1,0.2\n");
  ExpectBadInput(box, "calibrate --data header.csv --out cal", {"header.csv", "density"}, 4);
  ExpectBadInput(box, "calibrate --data fd.csv --lanes -5 --out cal", {"--lanes"}, 4);
  ExpectBadInput(box, "calibrate --data missing.csv --out cal", {"missing.csv"}, 4);
  // Too few samples to fit both branches: exit 1 (data that cannot be fitted).
  WriteText(box.dir / "few.csv", csv.substr(0, LineStart(csv, 7)));  // header + 5 samples
  r = box.Run("calibrate --data few.csv --out cal --quiet");
  BOOST_TEST(r.exit_code == 1, r.out << r.err);
}

BOOST_AUTO_TEST_CASE(compare) {
  Sandbox box;
  MakeGains(box);
  CliResult r = RunOk(box, "compare --gains gains.json --json c.json");
  // The small scenario has no estimation section: the paper's setting, labelled.
  BOOST_TEST(Contains(r.out, "paper reproduction"));
  BOOST_TEST(Contains(r.out, "UKF, Q and R tuned"));
  BOOST_TEST(json::parse(ReadText(box.dir / "c.json"))["format"] == "rampart-estimation-study");
  fs::remove(box.dir / "c.json");
  r = box.Run("compare --gains gains.json --table-two --json c.json");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(Contains(r.out, "Observer versus UKF"));
  fs::remove(box.dir / "c.json");
  // An unknown estimator is bad input.
  ExpectBadInput(box, "compare --gains gains.json --estimators enkf,bogus --json c.json", {"bogus"}, 2);
  WriteEditedGains(box, "nan.json", [](json& g) { g["P"][1][1] = nullptr; });
  ExpectBadInput(box, "compare --gains nan.json --json c.json", {"nan.json", "P[2][2]"}, 3);
  ExpectBadInput(box, "compare --gains gains.json --initial-density-fraction 2 --json c.json",
                 {"--initial-density-fraction"}, 3);
  json j = json::parse(kSmallScenario);
  j["network"]["free_flow_speed_m_per_s"] = "fast";
  WriteText(box.dir / "word.json", j.dump());
  ExpectBadInput(box, "compare --gains gains.json --scenario word.json --json c.json",
                 {"word.json", "network.free_flow_speed_m_per_s"}, 4);
  ExpectBadInput(box, "compare --gains missing.json --json c.json", {"missing.json"}, 4);
}

BOOST_AUTO_TEST_SUITE_END()
