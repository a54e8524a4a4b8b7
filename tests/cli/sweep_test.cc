// `rampart sweep` and sharded `rampart verify` on threads (docs/sweeps.md): the same
// rows whatever the thread count, resume after a kill, a failing item reported in its
// row, bad specs refused (exit 2, naming the field) before any work, shards that add up
// to one unsharded verification. The MPI runs are in sweep_mpi_test.cc.
#include <cmath>
#include <cstdio>

#include "sweep_fixture.h"

using namespace rampart::testing;
using namespace rampart::testing::sweep;

BOOST_AUTO_TEST_SUITE(sweep_test)

BOOST_AUTO_TEST_CASE(same_rows_with_one_or_two_threads_and_failing_item_in_its_row) {
  Sandbox box;
  WriteText(box.dir / "small.json", kScenario);
  WriteText(box.dir / "spec.json", Spec(R"(, "items": [{"layout": "s1,s9"}])"));
  const auto one = box.Run("sweep spec.json --threads 1 --out one.csv --quiet");
  const auto two = box.Run("sweep spec.json --threads 2 --out two.csv");
  // The failing item is reported, the sweep completes: exit 1 for "some item failed".
  BOOST_TEST(one.exit_code == 1, one.out + one.err);
  BOOST_TEST(two.exit_code == 1, two.out + two.err);
  BOOST_TEST(Contains(one.out, "1 item(s) failed"));
  const auto a = RowsWithoutTiming(ReadText(box.dir / "one.csv"));
  const auto b = RowsWithoutTiming(ReadText(box.dir / "two.csv"));
  BOOST_TEST_REQUIRE(a.size() == 14u);  // header + 13 rows
  BOOST_TEST(a == b, boost::test_tools::per_element());
  BOOST_TEST((Contains(a[13], "12,") && Contains(a[13], ",error,") && Contains(a[13], "s9")), a[13]);
  int decided = 0;
  for (int r = 1; r <= 12; ++r) decided += Contains(a[r], ",certified,") || Contains(a[r], ",refuted,");
  BOOST_TEST(decided == 12);
  BOOST_TEST(Contains(two.err, "sweep: 13/13 done"));
}

BOOST_AUTO_TEST_CASE(resume_after_kill_loses_no_row) {
  Sandbox box;
  WriteText(box.dir / "small.json", kScenario);
  WriteText(box.dir / "spec.json", Spec());
  const auto reference = box.Run("sweep spec.json --threads 1 --out reference.csv --quiet");
  BOOST_TEST_REQUIRE(reference.exit_code == 0, reference.out + reference.err);

  // Start, wait for the first rows, kill -9 mid-run.
  const int lines_at_kill = KillWhenLines(box, Quoted(Cli()) + " sweep spec.json --threads 1 --quiet", "results.csv", 3, SIGKILL);
  const int rows_at_kill = lines_at_kill - 1;
  BOOST_TEST_MESSAGE("killed with " << rows_at_kill << " of 12 rows written");
  BOOST_TEST(rows_at_kill >= 2);
  BOOST_WARN_MESSAGE(rows_at_kill < 12, "the sweep finished before the kill");
  // Every line in the file is a whole row; keep the first two (as if killed then, the
  // same whatever the machine's speed) and add the partial line a kill in the middle of
  // a write leaves: it must not count as a row.
  {
    std::istringstream in(ReadText(box.dir / "results.csv"));
    std::string kept, line;
    for (int k = 0; k < 3 && std::getline(in, line); ++k) kept += line + "\n";
    WriteText(box.dir / "results.csv", kept + "11,0123456789abcdef,certif");
  }
  const int rows_kept = 2;
  const auto resumed = box.Run("sweep spec.json --threads 2");
  BOOST_TEST(resumed.exit_code == 0, resumed.out + resumed.err);
  BOOST_TEST(Contains(resumed.out, std::to_string(rows_kept) + " already done"), resumed.out);
  BOOST_TEST(RowsWithoutTiming(ReadText(box.dir / "results.csv")) ==
                 RowsWithoutTiming(ReadText(box.dir / "reference.csv")),
             boost::test_tools::per_element());
  // Run again: nothing to do, the file is unchanged.
  const auto again = box.Run("sweep spec.json");
  BOOST_TEST(again.exit_code == 0);
  BOOST_TEST(Contains(again.out, "12 already done, 0 run now"), again.out);
}

BOOST_AUTO_TEST_CASE(bad_specs_exit_2_naming_the_field_before_any_work) {
  Sandbox box;
  WriteText(box.dir / "small.json", kScenario);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"task": "certify", "output": "r.csv", "grid": {"alpah": [0.1]}})", "grid.alpah"},
      {R"({"task": "certify", "output": "r.csv", "grid": {"alpha": []}})", "grid.alpha"},
      {R"({"task": "certify", "output": "r.csv", "items": [{"layout": "s1"}, {"scenario": "missing.json"}]})",
       "items[1].scenario"},
      {R"({"task": "certify", "output": "r.csv", "grid": {"alpha": [0.1, 1.5]}})", "grid.alpha[1]"},
      {R"({"task": "certify", "output": "r.txt", "items": [{"layout": "s1"}]})", "output"},
      {R"({"task": "certfy", "output": "r.csv", "items": [{"layout": "s1"}]})", "task"},
      {R"({"task": "certify", "output": "r.csv", "colour": 1, "items": [{"layout": "s1"}]})", "colour"},
      {R"({"task": "certify", "output": "r.csv"})", "grid"},
      {R"({"task": "verify", "output": "r.csv", "verify": {"gains": "nope.json"}})", "verify.gains"},
  };
  ExpectRefusedBeforeAnyWork(box, cases);
}

BOOST_AUTO_TEST_CASE(sharded_verify_equals_one_run_and_mpi_equals_threads) {
  Sandbox box;
  const nlohmann::json a = CertifyAndVerifyWhole(box);
  const auto sharded = box.Run(std::string(kShardedVerify) +
                               "--shard-runs 7 --threads 2 --json sharded.json --results shards.jsonl");
  BOOST_TEST_REQUIRE(sharded.exit_code == 0, sharded.out + sharded.err);
  BOOST_TEST(CountLines(ReadText(box.dir / "shards.jsonl")) == 5);  // 7+7+7+7+2 runs
  // The report's totals are the same; only the per-run records and the timing differ.
  BOOST_TEST(a.dump() == Totals(ReadText(box.dir / "sharded.json")).dump());
  BOOST_TEST(a["covered_steps"].get<long>() > 0);
  BOOST_TEST(a["options"]["runs"].get<int>() == 30);

}

BOOST_AUTO_TEST_CASE(layout_witness_bound_meets_backward_greedy) {
  // On the full region every state of the N = 3 network has a decoupling witness, so the
  // witness bound is K >= 5; the 5-sensor layout certifies and no 4-sensor one does.
  Sandbox box;
  WriteText(box.dir / "small.json", kScenario);
  const auto r = box.Run("layout --scenario small.json --regions full --methods witness,backward --out-dir lay --quiet");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out + r.err);
  BOOST_TEST(Contains(r.out, "5 forced state(s) (s1,s2,s3,on1,off1), lower bound K >= 5"), r.out);
  BOOST_TEST(Contains(r.out, "5 is the minimum"), r.out);
  BOOST_TEST(Contains(r.out, "6 layouts evaluated"), r.out);  // all 5, then the five 4-sensor ones
  // Each 4-sensor layout leaves a forced state unmeasured: settled without a certify run.
  BOOST_TEST(Contains(r.out, "(1 certify runs; 5 (layout, region) pairs settled by the witness bound)"), r.out);
  BOOST_TEST(Contains(ReadText(box.dir / "lay/evaluations.csv"), "witness: "));
  const std::string front = ReadText(box.dir / "lay/front.csv");
  BOOST_TEST(CountLines(front) == 2, front);  // header + K = 5
  BOOST_TEST(Contains(front, "\n5,1.000000,"), front);
  BOOST_TEST(box.Exists("lay/winner_gains.json"));
  BOOST_TEST(Contains(ReadText(box.dir / "lay/winner_scenario.json"), "\"on_ramps\": [\n      1\n    ]"));
}

BOOST_AUTO_TEST_CASE(runs_without_verdict_name_the_solver_status_in_layout_sweep_and_certify) {
  // An SDP iteration limit of 3 forces a certify run that reaches no verdict
  // (MaxIterations): layout's evaluations.csv row and report.txt, the sweep's row and
  // certify's message carry the solver's status, iteration and final measures.
  Sandbox box;
  WriteText(box.dir / "small.json", kScenario);
  const auto r = box.Run("layout --scenario small.json --regions uncongested --methods swap --swap-evaluations 2 "
                         "--solver-max-iterations 3 --out-dir lay --quiet");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out + r.err);
  const std::string reason = "MaxIterations at iteration 3, pinf ";
  const std::string csv = ReadText(box.dir / "lay/evaluations.csv");
  BOOST_TEST(Contains(csv, ",\"failed: " + reason), csv);
  BOOST_TEST((Contains(csv, ", dinf ") && Contains(csv, ", gap ")), csv);
  const std::string report = ReadText(box.dir / "lay/report.txt");
  BOOST_TEST(Contains(report, "verdicts: 1 failed\n"), report);
  BOOST_TEST(Contains(report, "1 (layout, region) pair(s) reached no verdict"), report);
  BOOST_TEST(Contains(report, "the scenario's own layout on uncongested: failed: " + reason), report);

  WriteText(box.dir / "spec.json", R"({"task": "certify", "output": "r.csv", "design": {"solver_max_iterations": 3},
    "items": [{"scenario": "small.json", "region": "uncongested", "formulation": "multiplier"}]})");
  const auto s = box.Run("sweep spec.json --threads 1 --quiet");
  const std::string rows = ReadText(box.dir / "r.csv");
  BOOST_TEST((Contains(rows, ",failed,") && Contains(rows, reason)), s.out + s.err + rows);

  const auto c = box.Run("certify --scenario small.json --region uncongested --formulation multiplier "
                         "--solver-max-iterations 3");
  BOOST_TEST(c.exit_code == 1, c.out + c.err);
  BOOST_TEST(Contains(c.out, "SolverFailed: the SDP solver reached no conclusion: " + reason), c.out);
  // Without the limit the same request certifies: the limit, not the problem, ended the runs.
  BOOST_TEST(box.Run("certify --scenario small.json --region uncongested --formulation multiplier").exit_code == 0);
}

BOOST_AUTO_TEST_CASE(estimate_items_score_certified_layouts_and_refuted_ones_have_no_estimate) {
  Sandbox box;
  WriteText(box.dir / "small.json", ProtocolScenario());
  WriteText(box.dir / "spec.json", R"({"task": "estimate", "output": "est.jsonl",
    "defaults": {"scenario": "small.json", "region": "uncongested"}, "design": {"find_witnesses": false},
    "estimate": {"run": "training", "estimators": ["open_loop", "interpolation"]},
    "grid": {"layout": ["s1,s2,s3,on1,off1", "s2,on1"]}})");
  const auto r = box.Run("sweep spec.json --threads 1");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out + r.err);
  std::istringstream in(ReadText(box.dir / "est.jsonl"));
  std::vector<nlohmann::json> rows;
  for (std::string line; std::getline(in, line);) rows.push_back(nlohmann::json::parse(line));
  BOOST_TEST_REQUIRE(rows.size() == 2u);
  const nlohmann::json& all = rows[0];
  BOOST_TEST(all["status"] == "certified", all.dump());
  BOOST_TEST(all["run"] == "training");
  BOOST_TEST(all["run_seed"] == 2);
  BOOST_TEST(all["rmse"].get<double>() > 0.0);
  BOOST_TEST(all["free_rmse"].get<double>() >= 0.0);
  BOOST_TEST(all["rmse_open_loop"].is_number());
  BOOST_TEST(all["rmse_interpolation"].is_number());
  // On the test run, an item with the scenario's own layout scores what `rampart
  // compare` scores for the same certified gain on the same protocol.
  WriteText(box.dir / "test.json", R"({"task": "estimate", "output": "test.jsonl",
    "defaults": {"scenario": "small.json", "region": "uncongested"}, "design": {"find_witnesses": false},
    "items": [{"layout": "s1,s3,on1,off1"}]})");
  const auto t = box.Run("sweep test.json --threads 1");
  BOOST_TEST_REQUIRE(t.exit_code == 0, t.out + t.err);
  const nlohmann::json test = nlohmann::json::parse(ReadText(box.dir / "test.jsonl"));
  BOOST_TEST_REQUIRE(test["status"] == "certified", test.dump());
  BOOST_TEST(test["run"] == "test");
  BOOST_TEST(test["run_seed"] == 1);
  const auto g = box.Run("certify --scenario small.json --region uncongested --out g.json");
  BOOST_TEST_REQUIRE(g.exit_code == 0, g.out + g.err);
  const auto c = box.Run("compare --gains g.json --scenario small.json --estimators observer --json c.json");
  BOOST_TEST_REQUIRE(c.exit_code == 0, c.out + c.err);
  const nlohmann::json study = nlohmann::json::parse(ReadText(box.dir / "c.json"));
  BOOST_TEST(study["test_seed"] == 1);
  BOOST_TEST(study["estimators"][0]["key"] == "observer");
  BOOST_TEST(study["estimators"][0]["rmse"].get<double>() == test["rmse"].get<double>(),
             boost::test_tools::tolerance(1e-12));
  BOOST_TEST(test["rmse"].get<double>() != all["rmse"].get<double>());  // another run
  // A layout without the unmeasured states' sensors: refuted or certified, a refuted
  // row carries no estimate.
  if (rows[1]["status"] != "certified") BOOST_TEST(rows[1]["rmse"].is_null(), rows[1].dump());
}

// design.p_bandwidth / gain_radius: a sweep item is the structured design `rampart
// certify --p-bandwidth --gain-radius` makes (the same mu), not the dense one; layout
// takes the same options; a radius with the printed LMI or a negative one is refused.
BOOST_AUTO_TEST_CASE(structured_items_are_the_structured_design) {
  Sandbox box;
  WriteText(box.dir / "small.json", kScenario);
  const std::string layout = "s1,s2,s3,on1,off1";
  WriteText(box.dir / "spec.json", R"({"task": "certify", "output": "r.jsonl",
    "defaults": {"scenario": "small.json", "region": "uncongested", "layout": ")" + layout + R"("},
    "design": {"find_witnesses": false, "p_bandwidth": 0, "gain_radius": 0}, "items": [{}]})");
  const auto r = box.Run("sweep spec.json --threads 1 --quiet");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out + r.err);
  const nlohmann::json row = nlohmann::json::parse(ReadText(box.dir / "r.jsonl"));
  BOOST_TEST_REQUIRE(row["status"] == "certified", row.dump());
  const auto mu_of = [&](const std::string& options) {
    const auto c = box.Run("certify --scenario small.json --region uncongested --sensors " + layout + " " + options +
                           " --out g.json");
    BOOST_TEST_REQUIRE(c.exit_code == 0, c.out + c.err);
    return nlohmann::json::parse(ReadText(box.dir / "g.json"))["mu"].get<double>();
  };
  const double structured = mu_of("--p-bandwidth 0 --gain-radius 0");
  BOOST_TEST(row["mu"].get<double>() == structured, boost::test_tools::tolerance(1e-9));
  BOOST_TEST(std::fabs(mu_of("") - structured) > 1e-6 * structured, "the structure must change mu");
  const auto lay = box.Run("layout --scenario small.json --regions uncongested --methods backward --k-min 5 "
                           "--p-bandwidth 0 --gain-radius 0 --out-dir lay --quiet");
  BOOST_TEST_REQUIRE(lay.exit_code == 0, lay.out + lay.err);
  char mu_text[32];
  std::snprintf(mu_text, sizeof mu_text, "mu %.5f", structured);
  BOOST_TEST(Contains(lay.out, mu_text), lay.out);
  const auto printed = box.Run("layout --scenario small.json --formulation printed --gain-radius 1 --out-dir p --quiet");
  BOOST_TEST(printed.exit_code == 2, printed.out + printed.err);
  BOOST_TEST(Contains(printed.err, "--gain-radius"), printed.err);
  BOOST_TEST(!box.Exists("p"));
  // The structure is part of each item's key: the dense spec does not resume from the
  // structured results file.
  WriteText(box.dir / "dense.json", R"({"task": "certify", "output": "r.jsonl",
    "defaults": {"scenario": "small.json", "region": "uncongested", "layout": ")" + layout + R"("},
    "design": {"find_witnesses": false}, "items": [{}]})");
  const auto dense = box.Run("sweep dense.json --threads 1 --quiet");
  BOOST_TEST(dense.exit_code == 2, dense.out + dense.err);
  ExpectRefusedBeforeAnyWork(box, {{R"({"task": "certify", "output": "r.csv", "design": {"gain_radius": -1},
                                        "items": [{"layout": "s1"}]})", "design.gain_radius"},
                                   {R"({"task": "certify", "output": "r.csv", "design": {"gain_radius": 1},
                                        "items": [{"layout": "s1", "formulation": "printed"}]})", "design.gain_radius"}});
}

BOOST_AUTO_TEST_CASE(bad_estimate_specs_exit_2_naming_the_field) {
  Sandbox box;
  WriteText(box.dir / "small.json", ProtocolScenario());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"task": "certify", "output": "r.csv", "estimate": {}, "items": [{"layout": "s1"}]})", "estimate"},
      {R"({"task": "estimate", "output": "r.csv", "estimate": {"run": "train"}, "items": [{"layout": "s1"}]})",
       "estimate.run"},
      {R"({"task": "estimate", "output": "r.csv", "estimate": {"run": "training", "estimators": ["ukf_tuned"]},
           "items": [{"layout": "s1"}]})", "estimate.estimators[0]"},
      {R"({"task": "estimate", "output": "r.csv", "estimate": {"estimators": ["kalman"]}, "items": [{"layout": "s1"}]})",
       "estimate.estimators[0]"},
      {R"({"task": "estimate", "output": "r.csv", "estimate": {"seeds": 3}, "items": [{"layout": "s1"}]})",
       "estimate.seeds"},
      {R"({"task": "estimate", "output": "r.csv", "design": {"weights_from": "train/"}, "items": [{"layout": "s1"}]})",
       "design.weights_from"},
  };
  ExpectRefusedBeforeAnyWork(box, cases);
  // A scenario without an estimation section: the item's row is an error, the sweep exits 1.
  WriteText(box.dir / "plain.json", kScenario);
  WriteText(box.dir / "noprot.json", R"({"task": "estimate", "output": "r.csv",
    "design": {"find_witnesses": false},
    "items": [{"scenario": "plain.json", "layout": "s1,s2,s3,on1,off1", "region": "uncongested"}]})");
  const auto r = box.Run("sweep noprot.json --threads 1");
  BOOST_TEST(r.exit_code == 1, r.out + r.err);
  BOOST_TEST(Contains(ReadText(box.dir / "r.csv"), "estimation section"));
}

BOOST_AUTO_TEST_CASE(layout_by_training_rmse_writes_a_winner_that_loads) {
  Sandbox box;
  WriteText(box.dir / "small.json", ProtocolScenario());
  const auto r = box.Run(
      "layout --scenario small.json --regions uncongested --objective rmse --methods backward --k-min 4 --out-dir lay --quiet");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out + r.err);
  BOOST_TEST(Contains(r.out, "objective rmse"), r.out);
  BOOST_TEST(Contains(r.out, "training run (seed 2)"), r.out);
  const std::string front = ReadText(box.dir / "lay/front.csv");
  BOOST_TEST(Contains(front, "num_sensors,coverage,mu,rmse,layout\n4,"), front);
  // The front's RMSE column is filled for every certified K.
  std::istringstream in(front);
  std::string line;
  std::getline(in, line);
  int rows = 0;
  for (; std::getline(in, line); ++rows) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    BOOST_TEST_REQUIRE(cells.size() >= 4u, line);
    BOOST_TEST(std::stod(cells[3]) > 0.0, line);
  }
  BOOST_TEST(rows >= 1);
  // The winner's scenario has one period per sensor and runs as written.
  BOOST_TEST_REQUIRE(box.Exists("lay/winner_scenario.json"));
  const auto sim = box.Run("compare --gains lay/winner_gains.json --scenario lay/winner_scenario.json --estimators observer,interpolation");
  BOOST_TEST(sim.exit_code == 0, sim.out + sim.err);
  // Weighted by each layout's training run: the winner's gain file rechecks from the file
  // alone (its scenario's own sensors are the layout, so the weights are derived again).
  const auto w = box.Run("layout --scenario small.json --regions uncongested --objective rmse --weights-from protocol "
                         "--methods backward --k-min 4 --out-dir layw --quiet");
  BOOST_TEST_REQUIRE(w.exit_code == 0, w.out + w.err);
  BOOST_TEST(Contains(w.out, "--weights-from protocol"), w.out);
  const auto check = box.Run("check-gains layw/winner_gains.json");
  BOOST_TEST(check.exit_code == 0, check.out + check.err);
  BOOST_TEST(Contains(ReadText(box.dir / "layw/winner_gains.json"), "noise_weights"));
  // rmse needs a protocol: exit 2 naming the option.
  WriteText(box.dir / "plain.json", kScenario);
  const auto bad = box.Run("layout --scenario plain.json --objective rmse --out-dir lay2 --quiet");
  BOOST_TEST(bad.exit_code == 2, bad.out + bad.err);
  BOOST_TEST(Contains(bad.err, "--objective"), bad.err);
  BOOST_TEST(!box.Exists("lay2"));
}

BOOST_AUTO_TEST_SUITE_END()
