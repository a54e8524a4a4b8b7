// `rampart tune-observer`: the grid's certified designs scored on training runs of the
// scenario's protocol, the selection recorded in the gain file, bad input refused.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "cli_sandbox.h"
#include "../three_cells_protocol.h"

namespace {

using rampart::testing::Contains;
using rampart::testing::ExpectBadInput;
using rampart::testing::ReadText;
using rampart::testing::RunOk;
using rampart::testing::Sandbox;
using rampart::testing::WriteText;

// Five states, four sensors, the paper's diagram: certifies on 'uncongested' in a fraction
// of a second (tests/design/noise_weights_test.cc); test seed 3, weights from seed 4.
void WriteScenario(const Sandbox& box) {
  nlohmann::json j = rampart::testing::ThreeCellsPaperDiagramScenario();
  j["steps"] = 300;
  WriteText(box.dir / "s.json", j.dump());
}

}  // namespace

BOOST_AUTO_TEST_SUITE(tune_observer_test)

BOOST_AUTO_TEST_CASE(records_the_training_runs_the_grid_and_the_selection) {
  Sandbox box;
  WriteScenario(box);
  const auto r = RunOk(box, "tune-observer --scenario s.json --training-seeds 5,6,7 --weights 1x,none "
                            "--alphas 0.05,0.2 --out g.json");
  BOOST_TEST(Contains(r.err, "candidate 4/4"), r.err);
  BOOST_TEST(Contains(r.out, "wrote g.json"), r.out);
  const nlohmann::json g = nlohmann::json::parse(ReadText(box.dir / "g.json"));
  const nlohmann::json& t = g.at("tuning");
  BOOST_TEST(t.at("training").at("source") == "protocol");
  BOOST_TEST((t.at("training").at("seeds") == nlohmann::json::array({5, 6, 7})));
  BOOST_TEST(t.at("training").at("test_seed") == 3);
  BOOST_TEST(t.at("training").at("weights_seed") == 4);
  BOOST_TEST(t.contains("fitted"));  // the fitted rows are a stage of the default
  const nlohmann::json& c = t.at("candidates");
  BOOST_TEST_REQUIRE(c.size() == 4u);
  BOOST_TEST(c[0].at("weights_horizon_steps") == 60);  // 1x: the longest period, 60 s
  BOOST_TEST(c[2].at("weights_horizon_steps") == 0);
  // The rule, recomputed from the record: the least mean, or the first candidate within one
  // standard error of its paired difference to it.
  int best = -1;
  for (int i = 0; i < 4; ++i) {
    BOOST_TEST_REQUIRE(c[i].at("status") == "certified");
    BOOST_TEST_REQUIRE(c[i].at("training_rmse").size() == 3u);
    double mean = 0.0;
    for (double x : c[i].at("training_rmse")) mean += x / 3.0;
    BOOST_TEST(c[i].at("mean_rmse").get<double>() == mean, boost::test_tools::tolerance(1e-12));
    if (best < 0 || mean < c[best].at("mean_rmse").get<double>()) best = i;
  }
  int selected = -1;
  for (int i = 0; i < 4 && selected < 0; ++i) {
    std::vector<double> d;
    for (int j = 0; j < 3; ++j) d.push_back(c[i]["training_rmse"][j].get<double>() - c[best]["training_rmse"][j].get<double>());
    const double m = (d[0] + d[1] + d[2]) / 3.0;
    const double se = std::sqrt(((d[0] - m) * (d[0] - m) + (d[1] - m) * (d[1] - m) + (d[2] - m) * (d[2] - m)) / 2.0 / 3.0);
    if (m <= se) selected = i;
  }
  BOOST_TEST(t.at("best_mean") == c[best].at("label"));
  BOOST_TEST(t.at("selected") == c[selected].at("label"));
  // The file is the selected candidate's, and it still loads and rechecks.
  BOOST_TEST(g.at("alpha").get<double>() == c[selected].at("alpha").get<double>());
  BOOST_TEST(g.contains("noise_weights") == (c[selected].at("weights_horizon_steps").get<int>() > 0));
  RunOk(box, "check-gains g.json");
}

// --schedule: the selected design with one schedule candidate per (q / r, rows, f), the
// design without a schedule first; the record lists them, the file carries the selected one
// (or none) and rechecks (check-gains rederives each class gain).
BOOST_AUTO_TEST_CASE(schedule_candidates_are_chosen_by_the_same_rule) {
  Sandbox box;
  WriteScenario(box);
  const auto r = RunOk(box, "tune-observer --scenario s.json --training-seeds 5,6 --weights 1x --alphas 0.05 --schedule "
                            "--schedule-q 1e-7,1e-6 --schedule-r 1e-6,1e-5 --schedule-rows -1,0 --schedule-thresholds 0 "
                            "--out g.json");
  BOOST_TEST(Contains(r.out, "schedule on the selected design"), r.out);
  const nlohmann::json g = nlohmann::json::parse(ReadText(box.dir / "g.json"));
  const nlohmann::json& s = g.at("tuning").at("schedule");
  BOOST_TEST(!g.at("tuning").contains("fitted"));  // --schedule replaces the fitted stage
  // q / r: 0.1, 0.01 and 1 (1e-6 / 1e-6); 1e-6 / 1e-5 repeats 0.1 and is left out.
  const nlohmann::json& c = s.at("candidates");
  BOOST_TEST_REQUIRE(c.size() == 7u);
  BOOST_TEST(c[0].at("label") == "no schedule");
  const std::string selected = s.at("selected");
  BOOST_TEST(g.contains("schedule") == (selected != "no schedule"), selected);
  RunOk(box, "check-gains g.json");
  ExpectBadInput(box, "tune-observer --scenario s.json --training-seeds 5,6 --schedule --schedule-r 0 --out h.json",
                 {"--schedule-r"}, box.Entries());
}

// --fitted on a congested variant (demand above the sections' capacity): the fitted
// candidates are scored by the same rule against the design without a schedule, each file
// of --candidates runs in estimate and passes check-gains, and a malformed row is bad input
// for both (file and field named, nothing written).
BOOST_AUTO_TEST_CASE(fitted_candidates_are_chosen_by_the_same_rule) {
  Sandbox box;
  nlohmann::json j = rampart::testing::ThreeCellsPaperDiagramScenario();
  j["steps"] = 300;
  j["inputs"]["generator"]["mainline_demand_veh_per_s"] = 0.9;
  WriteText(box.dir / "s.json", j.dump());
  const auto r = RunOk(box, "tune-observer --scenario s.json --training-seeds 5,6 --weights 1x --alphas 0.05 --fitted "
                            "--fitted-lambdas 1e-2,1e-4 --fitted-min-steps 2 --candidates c --out g.json");
  BOOST_TEST(Contains(r.out, "fitted gain rows on the selected design"), r.out);
  const nlohmann::json g = nlohmann::json::parse(ReadText(box.dir / "g.json"));
  const nlohmann::json& f = g.at("tuning").at("fitted");
  BOOST_TEST(f.at("scores") == "each run by the rows fitted on the other runs");
  const nlohmann::json& c = f.at("candidates");
  BOOST_TEST_REQUIRE(c.size() == 3u);
  BOOST_TEST(c[0].at("label") == "no schedule");
  BOOST_TEST_REQUIRE(c[1].at("rows").get<int>() > 0, c.dump());
  const std::string selected = f.at("selected");
  BOOST_TEST(g.contains("schedule") == (selected != "no schedule"), selected);
  const auto check = RunOk(box, "check-gains c/fitted-1.json");
  BOOST_TEST(Contains(check.out, "fitted rows"), check.out);
  RunOk(box, "simulate --scenario s.json --steps 60 --out sim");
  RunOk(box, "estimate --gains c/fitted-1.json --measurements sim/measurements.csv --inputs "
                            "sim/inputs.csv --out est");
  BOOST_TEST(box.Exists("est/summary.json"));
  nlohmann::json bad = nlohmann::json::parse(ReadText(box.dir / "c" / "fitted-1.json"));
  bad["schedule"]["row_gains"][0]["pattern"] = 0;
  WriteText(box.dir / "bad.json", bad.dump());
  const int entries = box.Entries();
  ExpectBadInput(box, "check-gains bad.json", {"bad.json", "schedule.row_gains[1].pattern"}, entries);
  ExpectBadInput(box, "estimate --gains bad.json --measurements sim/measurements.csv --inputs sim/inputs.csv --out e2",
                 {"bad.json", "schedule.row_gains[1].pattern"}, entries);
  ExpectBadInput(box, "tune-observer --scenario s.json --training-seeds 5,6 --fitted --fitted-lambdas 0 --out h.json",
                 {"--fitted-lambdas"}, entries);
  ExpectBadInput(box, "tune-observer --scenario s.json --training-seeds 5,6 --fitted --schedule --out h.json",
                 {"--fitted", "either --schedule or --fitted"}, entries);
}

// Training runs on disk (two `rampart simulate` runs): weights from the first directory,
// every candidate scored on both, the record names the directories; --no-fitted leaves out
// the fitted stage.
BOOST_AUTO_TEST_CASE(tunes_on_training_directories) {
  Sandbox box;
  WriteScenario(box);
  RunOk(box, "simulate --scenario s.json --seed 11 --out r1 --quiet");
  RunOk(box, "simulate --scenario s.json --seed 12 --out r2 --quiet");
  const auto r = RunOk(box, "tune-observer --scenario s.json --training r1 --training r2 --training-periods 20,20,30,60 "
                            "--weights 1x,0.5x,none --alphas 0.05 --no-fitted --candidates cands --out g.json");
  const nlohmann::json t = nlohmann::json::parse(ReadText(box.dir / "g.json")).at("tuning");
  BOOST_TEST(!t.contains("fitted"));  // --no-fitted
  BOOST_TEST(t.at("training").at("source") == "directories");
  BOOST_TEST((t.at("training").at("directories") == nlohmann::json::array({"r1", "r2"})));
  BOOST_TEST(t.at("training").at("weights_directory") == "r1");
  const nlohmann::json& c = t.at("candidates");
  BOOST_TEST_REQUIRE(c.size() == 3u);
  BOOST_TEST(c[0].at("weights_horizon_steps") == 60);
  BOOST_TEST(c[1].at("weights_horizon_steps") == 30);
  for (const nlohmann::json& k : c) BOOST_TEST(k.at("training_rmse").size() == 2u);
  BOOST_TEST(box.Exists("cands/candidate-1.json"));
  BOOST_TEST(box.Exists("cands/candidate-3.json"));
  RunOk(box, "check-gains g.json");
}

// The default grid, the one rule of docs/decisions.md for every case: the weightings 1x, 2x,
// 0.5x, none (weights-major, the preference order) times the decay rates 0.05, 0.1, 0.025.
BOOST_AUTO_TEST_CASE(the_default_grid_is_four_weightings_times_three_decay_rates) {
  Sandbox box;
  WriteScenario(box);
  RunOk(box, "tune-observer --scenario s.json --training-seeds 5,6 --out g.json");
  const nlohmann::json t = nlohmann::json::parse(ReadText(box.dir / "g.json")).at("tuning");
  BOOST_TEST((t.at("grid").at("alphas") == nlohmann::json::array({0.05, 0.1, 0.025})));
  BOOST_TEST((t.at("grid").at("weights") == nlohmann::json::array({"1x", "2x", "0.5x", "none"})));
  const nlohmann::json& c = t.at("candidates");
  BOOST_TEST_REQUIRE(c.size() == 12u);
  const std::vector<int> horizons = {60, 120, 30, 0};  // the longest period is 60 steps
  const std::vector<double> alphas = {0.05, 0.1, 0.025};
  for (size_t i = 0; i < c.size(); ++i) {
    BOOST_TEST(c[i].at("weights_horizon_steps").get<int>() == horizons[i / 3], "candidate " << i);
    BOOST_TEST(c[i].at("alpha").get<double>() == alphas[i % 3], "candidate " << i);
  }
}

// A limit shorter than any design: no candidate, exit 1, no gain file (the limit is checked
// before each candidate, so 1 ns has always passed by the first).
BOOST_AUTO_TEST_CASE(a_time_limit_that_leaves_no_candidate_writes_nothing) {
  Sandbox box;
  WriteScenario(box);
  const auto r = box.Run("tune-observer --scenario s.json --training-seeds 5 --time-limit 1e-9 --out g.json");
  BOOST_TEST(r.exit_code == 1, r.err);
  BOOST_TEST(Contains(r.out, "before the time limit"), r.out);
  BOOST_TEST(!box.Exists("g.json"));
}

BOOST_AUTO_TEST_CASE(bad_input_exits_2_naming_the_field_and_writes_nothing) {
  Sandbox box;
  WriteScenario(box);
  const std::string base = "tune-observer --scenario s.json --out g.json ";
  ExpectBadInput(box, base + "--training-seeds 5 --weights ''", {"--weights"}, 1);
  ExpectBadInput(box, base + "--training-seeds 5 --weights 1x,0y", {"--weights", "0y"}, 1);
  ExpectBadInput(box, base + "--training-seeds 5 --alphas nan", {"--alphas"}, 1);
  ExpectBadInput(box, base + "--training-seeds 5 --alphas 1.5", {"--alphas"}, 1);
  ExpectBadInput(box, base + "--training-seeds 5,3", {"--training-seeds", "test seed 3"}, 1);
  ExpectBadInput(box, base + "--training-seeds 5,5", {"--training-seeds", "distinct"}, 1);
  ExpectBadInput(box, base + "--training-seeds 5 --training .", {"--training-seeds", "not both"}, 1);
  ExpectBadInput(box, base, {"--training-seeds", "neither"}, 1);
  ExpectBadInput(box, base + "--training-seeds 5 --training-periods 30", {"--training-periods"}, 1);
  ExpectBadInput(box, base + "--training missing_dir", {"--training", "missing_dir"}, 1);
}

BOOST_AUTO_TEST_SUITE_END()
