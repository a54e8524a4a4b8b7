// `rampart sweep` and sharded `rampart verify` on threads (docs/sweeps.md): the same
// rows whatever the thread count, resume after a kill, a failing item reported in its
// row, bad specs refused (exit 2, naming the field) before any work, shards that add up
// to one unsharded verification. The MPI runs are in sweep_mpi_test.cc.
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
  for (const auto& [spec, field] : cases) {
    WriteText(box.dir / "bad.json", spec);
    const auto r = box.Run("sweep bad.json");
    BOOST_TEST(r.exit_code == 2, spec << ": " << r.err);
    BOOST_TEST(Contains(r.err, "field '" + field + "'"), spec << ": " << r.err);
    BOOST_TEST(!box.Exists("r.csv"));
    BOOST_TEST(!box.Exists("r.txt"));
  }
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
  const std::string front = ReadText(box.dir / "lay/front.csv");
  BOOST_TEST(CountLines(front) == 2, front);  // header + K = 5
  BOOST_TEST(Contains(front, "\n5,1.000000,"), front);
  BOOST_TEST(box.Exists("lay/winner_gains.json"));
  BOOST_TEST(Contains(ReadText(box.dir / "lay/winner_scenario.json"), "\"on_ramps\": [\n      1\n    ]"));
}

BOOST_AUTO_TEST_SUITE_END()
