// `rampart estimate --baselines --training DIR`: the baselines' UKF and EnKF tuned on training
// runs by the UKF grid and the least mean RMSE over the runs, recorded in summary.json; without
// --training the row says its Q, R were given; training data that is the test run's, or bad,
// is refused with exit 2 and nothing written.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "cli_sandbox.h"
#include "../three_cells_protocol.h"

namespace {

namespace fs = std::filesystem;
namespace rt = rampart::testing;
using rt::Sandbox;

// Five states, four sensors (sections 1 and 3, both ramps), periods 20, 20, 30, 60 s; three
// simulated runs: seeds 11 and 12 train, 13 tests.
void WriteEstimateTrainingRuns(const Sandbox& box) {
  nlohmann::json j = rampart::testing::ThreeCellsPaperDiagramScenario();
  j["steps"] = 300;
  rt::WriteText(box.dir / "s.json", j.dump());
  for (const char* run : {"11 --out r1", "12 --out r2", "13 --out r3"})
    rt::RunOk(box, std::string("simulate --scenario s.json --quiet --seed ") + run);
}

// `estimate` on run `test` with the UKF alone and every baseline, the test's periods.
std::string EstimateOnRun(const std::string& test, const std::string& out) {
  return "estimate --filter ukf --scenario s.json --measurements " + test + "/measurements.csv --inputs " + test +
         "/inputs.csv --truth " + test + "/states.csv --sensor-periods 20,20,30,60 --baselines --out " + out;
}

std::string GivenNoise(double q, double r) {
  std::ostringstream s;
  s << std::setprecision(17) << " --ukf-process-noise " << q << " --ukf-measurement-noise " << r;
  return s.str();
}

const nlohmann::json& BaselineRow(const nlohmann::json& summary, const std::string& key) {
  for (const nlohmann::json& row : summary.at("baselines"))
    if (row.at("key") == key) return row;
  BOOST_FAIL("no baseline row " << key);
  return summary;
}

// Line `line` (1-based, the header is 1) of a CSV with cell `column` (0-based) replaced.
std::string WithCsvCell(const std::string& csv, int line, int column, const std::string& value) {
  std::vector<std::string> lines;
  std::istringstream in(csv);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::string& l = lines.at(line - 1);
  size_t begin = 0;
  for (int c = 0; c < column; ++c) begin = l.find(',', begin) + 1;
  const size_t end = l.find(',', begin);
  l = l.substr(0, begin) + value + (end == std::string::npos ? "" : l.substr(end));
  std::string out;
  for (const std::string& x : lines) out += x + "\n";
  return out;
}

void CopyRun(const Sandbox& box, const std::string& from, const std::string& to) {
  fs::create_directories(box.dir / to);
  for (const char* f : {"states.csv", "inputs.csv", "measurements.csv"})
    fs::copy_file(box.dir / from / f, box.dir / to / f);
}

}  // namespace

BOOST_AUTO_TEST_SUITE(estimate_training_test)

BOOST_AUTO_TEST_CASE(the_tuned_row_uses_the_training_grids_least_mean_q_and_r) {
  Sandbox box;
  WriteEstimateTrainingRuns(box);
  const auto r = rt::RunOk(box, EstimateOnRun("r3", "e") + " --training r1 --training r2");
  BOOST_TEST(rt::Contains(r.out, "grid search on 2 training runs (r1, r2)"), r.out);
  const nlohmann::json e = nlohmann::json::parse(rt::ReadText(box.dir / "e/summary.json"));
  const nlohmann::json& t = e.at("ukf_tuning");
  BOOST_TEST(t.at("source") == "grid search on 2 training runs (r1, r2)");
  BOOST_TEST((t.at("runs") == nlohmann::json::array({"r1", "r2"})));
  // The documented grid, q-major: q in {1e-7, ..., 1e-4} x r in {1e-6, 1e-5, 1e-4}.
  BOOST_TEST_REQUIRE(t.at("q").size() == 12u);
  BOOST_TEST(t.at("q")[11].get<double>() == 1e-4);
  BOOST_TEST(t.at("r")[1].get<double>() == 1e-5);
  // The rule, recomputed from the record: the least mean over the two runs.
  int best = -1;
  for (int i = 0; i < 12; ++i) {
    const nlohmann::json& runs = t.at("training_rmse_per_run")[i];
    BOOST_TEST_REQUIRE(runs.size() == 2u);
    const double mean = (runs[0].get<double>() + runs[1].get<double>()) / 2.0;
    BOOST_TEST(t.at("training_rmse")[i].get<double>() == mean, boost::test_tools::tolerance(1e-12));
    if (best < 0 || mean < t.at("training_rmse")[best].get<double>()) best = i;
  }
  const double q = t.at("q")[best].get<double>(), rr = t.at("r")[best].get<double>();
  BOOST_TEST(t.at("best_q").get<double>() == q);
  BOOST_TEST(t.at("best_r").get<double>() == rr);
  const nlohmann::json& tuned = BaselineRow(e, "ukf_tuned");
  BOOST_TEST(tuned.at("name") == "UKF, Q and R tuned");
  BOOST_TEST(rt::Contains(tuned.at("settings").get<std::string>(), "grid search on 2 training runs"));
  // The tuned row and the EnKF are the UKF and EnKF run with that q, r given.
  rt::RunOk(box, EstimateOnRun("r3", "g") + GivenNoise(q, rr));
  const nlohmann::json g = nlohmann::json::parse(rt::ReadText(box.dir / "g/summary.json"));
  BOOST_TEST(BaselineRow(g, "ukf_tuned").at("name") == "UKF, Q and R given");
  BOOST_TEST(BaselineRow(g, "ukf_tuned").at("rmse").get<double>() == tuned.at("rmse").get<double>(),
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(BaselineRow(g, "enkf").at("rmse").get<double>() == BaselineRow(e, "enkf").at("rmse").get<double>(),
             boost::test_tools::tolerance(1e-12));
  // A training score is that UKF's test RMSE on the training run (same reader, same periods).
  rt::RunOk(box, EstimateOnRun("r1", "on_r1") + GivenNoise(q, rr));
  const nlohmann::json on_r1 = nlohmann::json::parse(rt::ReadText(box.dir / "on_r1/summary.json"));
  BOOST_TEST(BaselineRow(on_r1, "ukf_tuned").at("rmse").get<double>() ==
                 t.at("training_rmse_per_run")[best][0].get<double>(),
             boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(without_training_runs_the_row_says_q_and_r_were_given) {
  Sandbox box;
  WriteEstimateTrainingRuns(box);
  const auto r = rt::RunOk(box, EstimateOnRun("r3", "e") + GivenNoise(1e-6, 1e-5));
  BOOST_TEST(rt::Contains(r.out, "UKF, Q and R given"), r.out);
  BOOST_TEST(rt::Contains(r.out, "not tuned"), r.out);
  BOOST_TEST(!rt::Contains(r.out, "Q and R tuned"), r.out);
  const nlohmann::json e = nlohmann::json::parse(rt::ReadText(box.dir / "e/summary.json"));
  BOOST_TEST(e.at("ukf_tuning").at("source") == "given, not tuned");
  BOOST_TEST(e.at("ukf_tuning").at("best_q").get<double>() == 1e-6);
  BOOST_TEST(rt::Contains(BaselineRow(e, "ukf_tuned").at("settings").get<std::string>(), "Q = 1e-06 I, R = 1e-05 I"));
  BOOST_TEST(rt::Contains(BaselineRow(e, "enkf").at("settings").get<std::string>(), "given, not tuned"));
}

BOOST_AUTO_TEST_CASE(training_data_of_the_test_run_or_bad_training_data_exits_2_and_writes_nothing) {
  Sandbox box;
  WriteEstimateTrainingRuns(box);
  CopyRun(box, "r3", "copy");  // the test run under another name
  CopyRun(box, "r1", "nan");
  rt::WriteText(box.dir / "nan/states.csv", WithCsvCell(rt::ReadText(box.dir / "r1/states.csv"), 6, 3, "nan"));
  CopyRun(box, "r1", "short");
  const std::string states = rt::ReadText(box.dir / "r1/states.csv");
  rt::WriteText(box.dir / "short/states.csv", states.substr(0, states.find('\n', states.size() / 2) + 1));
  CopyRun(box, "r1", "sensor");  // a reading of section 2, which has no sensor
  rt::WriteText(box.dir / "sensor/measurements.csv",
            WithCsvCell(rt::ReadText(box.dir / "r1/measurements.csv"), 1, 2, "y1_section_2"));
  const int entries = box.Entries();
  const std::string base = EstimateOnRun("r3", "e");
  rt::ExpectBadInput(box, base + " --training r3", {"r3/measurements.csv", "other than the test run", "the same file"},
                 entries);
  rt::ExpectBadInput(box, base + " --training r1 --training copy", {"copy/measurements.csv", "the same data"}, entries);
  rt::ExpectBadInput(box, base + " --training missing_dir", {"--training", "missing_dir"}, entries);
  rt::ExpectBadInput(box, base + " --training r1 --training r1", {"--training", "distinct"}, entries);
  rt::ExpectBadInput(box, base + " --training nan", {"nan/states.csv", "column", "finite"}, entries);
  rt::ExpectBadInput(box, base + " --training short", {"short/states.csv", "rows"}, entries);
  rt::ExpectBadInput(box, base + " --training sensor", {"sensor/measurements.csv", "y1_section_2"}, entries);
  rt::ExpectBadInput(box, base + " --training r1 --training-periods 20,30", {"--training-periods"}, entries);
  rt::ExpectBadInput(box, base + " --training-periods 20", {"--training-periods", "--training"}, entries);
  const std::string no_baselines = "estimate --filter ukf --scenario s.json --measurements r3/measurements.csv "
                                   "--truth r3/states.csv --training r1 --out e";
  rt::ExpectBadInput(box, no_baselines, {"--training", "--baselines"}, entries);
}

BOOST_AUTO_TEST_SUITE_END()
