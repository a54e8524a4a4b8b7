// `rampart layout --objective componentwise` (docs/sweeps.md, "Layout planning"): each
// layout's certified gain scored by the componentwise bound's coverage along protocol
// runs; the winner's gain file, verified directly with the same runs, has the coverage
// the front reports; threads and MPI ranks give the same front; bad input exits 2 with
// nothing written.
#include <cmath>
#include <sstream>

#include "sweep_fixture.h"

using namespace rampart::testing;
using namespace rampart::testing::sweep;

namespace {

// Searches from two sensors up, 3 runs x 150 steps per layout, the winner at most 4 sensors.
constexpr const char* kComponentwiseLayout =
    "layout --scenario small.json --objective componentwise --runs 3 --steps 150 --methods backward,forward "
    "--k-min 2 --budget 4 --quiet ";

// The front.csv rows as cells, header first.
std::vector<std::vector<std::string>> CsvCells(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(csv);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(0, line.find(",\"")));  // the quoted layout last
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(layout_componentwise_test)

BOOST_AUTO_TEST_CASE(componentwise_winner_has_the_coverage_of_a_direct_verify) {
  Sandbox box;
  WriteText(box.dir / "small.json", ProtocolScenario());
  const auto r = box.Run(std::string(kComponentwiseLayout) + "--threads 1 --out-dir lay");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out + r.err);
  BOOST_TEST(Contains(r.out, "objective componentwise"), r.out);
  BOOST_TEST(Contains(r.out, "along 3 protocol runs x 150 steps"), r.out);
  BOOST_TEST(Contains(r.out, "gain radius 0"), r.out);  // the objective's default
  BOOST_TEST(Contains(r.out, "winner: 4 sensors"), r.out);
  for (const char* f : {"front.csv", "evaluations.csv", "report.txt", "winner_gains.json", "winner_scenario.json"})
    BOOST_TEST(box.Exists(std::string("lay/") + f), f);
  const auto rows = CsvCells(ReadText(box.dir / "lay/front.csv"));
  BOOST_TEST_REQUIRE(rows.size() == 4u);  // header, K = 2, 3, 4
  BOOST_TEST(rows[0] == (std::vector<std::string>{"num_sensors", "coverage", "mu", "rmse", "mean_bound_veh_per_km",
                                                  "congested_claim_share", "layout"}),
             boost::test_tools::per_element());
  BOOST_TEST_REQUIRE(rows[3].size() >= 5u);
  BOOST_TEST(rows[3][0] == "4");
  const double coverage = std::stod(rows[3][1]), mean_bound = std::stod(rows[3][4]);
  BOOST_TEST(coverage > 0.0);
  BOOST_TEST(coverage <= 1.0);
  // The written gain file, verified with the same runs: the winner's coverage and mean bound
  // (front.csv's 6 and 8 significant digits).
  const auto v = box.Run("verify --gains lay/winner_gains.json --protocol --componentwise --observer plain --runs 3 "
                         "--steps 150 --json v.json");
  BOOST_TEST(nlohmann::json::parse(ReadText(box.dir / "v.json"))["componentwise"]["window_steps"] == 10);
  BOOST_TEST_REQUIRE(v.exit_code == 0, v.out + v.err);
  const nlohmann::json cw = nlohmann::json::parse(ReadText(box.dir / "v.json"))["componentwise"];
  BOOST_TEST(cw["coverage"].get<double>() == coverage, boost::test_tools::tolerance(1e-5));
  BOOST_TEST(std::fabs(cw["mean_bound_veh_per_km"].get<double>() - mean_bound) <= 1e-6 * mean_bound);
  BOOST_TEST(cw["violations"].get<int>() == 0);
  // On other runs the same gain's mean bound differs: the front's figures are those of its runs.
  const auto other = box.Run("verify --gains lay/winner_gains.json --protocol --componentwise --observer plain --runs 3 "
                             "--steps 150 --seed 9 --json other.json");
  BOOST_TEST_REQUIRE(other.exit_code == 0, other.out + other.err);
  const double other_bound =
      nlohmann::json::parse(ReadText(box.dir / "other.json"))["componentwise"]["mean_bound_veh_per_km"].get<double>();
  BOOST_TEST(std::fabs(other_bound - mean_bound) > 1e-4 * mean_bound);
}

// --componentwise-window 0 (the one-step bound) reaches every layout's item: the winner's
// coverage is the one-step one of verify, not the windowed one (they differ here at K = 2).
BOOST_AUTO_TEST_CASE(componentwise_window_is_the_one_each_layout_is_scored_with) {
  Sandbox box;
  WriteText(box.dir / "small.json", ProtocolScenario());
  const auto r = box.Run("layout --scenario small.json --objective componentwise --runs 3 --steps 150 --methods "
                         "backward --k-min 2 --budget 2 --componentwise-window 0 --quiet --threads 1 --out-dir lay");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.out + r.err);
  BOOST_TEST(Contains(r.out, "theorem C, one step"), r.out);
  const auto rows = CsvCells(ReadText(box.dir / "lay/front.csv"));
  BOOST_TEST_REQUIRE(rows.size() == 2u);
  BOOST_TEST_REQUIRE(rows[1].size() >= 2u);
  const double coverage = std::stod(rows[1][1]);
  const auto coverage_of = [&](const std::string& window) {
    const auto v = box.Run("verify --gains lay/winner_gains.json --protocol --componentwise --observer plain --runs 3 "
                           "--steps 150 --json v.json" + window);
    BOOST_TEST_REQUIRE(v.exit_code == 0, v.out + v.err);
    return nlohmann::json::parse(ReadText(box.dir / "v.json"))["componentwise"]["coverage"].get<double>();
  };
  BOOST_TEST(coverage_of(" --componentwise-window 0") == coverage, boost::test_tools::tolerance(1e-5));
  BOOST_TEST(std::fabs(coverage_of("") - coverage) > 1e-3);
}

BOOST_AUTO_TEST_CASE(componentwise_front_is_the_same_on_two_threads_and_two_ranks) {
  Sandbox box;
  WriteText(box.dir / "small.json", ProtocolScenario());
  const auto one = box.Run(std::string(kComponentwiseLayout) + "--threads 1 --out-dir one");
  BOOST_TEST_REQUIRE(one.exit_code == 0, one.out + one.err);
  const auto two = box.Run(std::string(kComponentwiseLayout) + "--threads 2 --out-dir two");
  BOOST_TEST_REQUIRE(two.exit_code == 0, two.out + two.err);
  const std::string front = ReadText(box.dir / "one/front.csv");
  BOOST_TEST(CountLines(front) == 4);
  BOOST_TEST(ReadText(box.dir / "two/front.csv") == front);
  BOOST_TEST(ReadText(box.dir / "two/evaluations.csv") == ReadText(box.dir / "one/evaluations.csv"));
  if (!HaveMpirun()) {
    BOOST_TEST_MESSAGE("mpirun is not installed (Debian openmpi-bin): skipping the MPI layout");
    return;
  }
  const auto mpi =
      RunCommand(box, std::string(kMpirun) + Quoted(Cli()) + " " + kComponentwiseLayout + "--out-dir ranks");
  BOOST_TEST_REQUIRE(mpi.exit_code == 0, mpi.out + mpi.err);
  BOOST_TEST(ReadText(box.dir / "ranks/front.csv") == front);
}

BOOST_AUTO_TEST_CASE(componentwise_bad_input_exits_2_writing_nothing) {
  Sandbox box;
  WriteText(box.dir / "small.json", ProtocolScenario());
  WriteText(box.dir / "plain.json", kScenario);
  const std::vector<std::pair<std::string, std::string>> cases = {
      // The objective scores along the estimation protocol's runs: a scenario without one.
      {"layout --scenario plain.json --objective componentwise --out-dir bad --quiet", "--objective"},
      {"layout --scenario small.json --objective componentwise --claim-level 0 --out-dir bad --quiet", "--claim-level"},
      {"layout --scenario small.json --objective componentwise --claim-level -20 --out-dir bad --quiet",
       "--claim-level"},
      {"layout --scenario small.json --objective componentwise --runs 0 --out-dir bad --quiet", "--runs"},
      {"layout --scenario small.json --objective componentwise --componentwise-window -1 --out-dir bad --quiet",
       "--componentwise-window"},
  };
  for (const auto& [command, field] : cases) {
    const auto r = box.Run(command);
    BOOST_TEST(r.exit_code == 2, command << ": " << r.out << r.err);
    BOOST_TEST(Contains(r.err, field), command << ": " << r.err);
    BOOST_TEST(!box.Exists("bad"), command);
  }
  // The sweep spec's componentwise fields, named when wrong, before any work.
  ExpectRefusedBeforeAnyWork(box, {
      {R"({"task": "estimate", "output": "r.csv", "estimate": {"run": "training", "runs": 3},
           "items": [{"scenario": "small.json", "layout": "s1"}]})", "estimate.runs"},
      {R"({"task": "estimate", "output": "r.csv", "estimate": {"run": "componentwise", "claim_level_veh_per_km": 0},
           "items": [{"scenario": "small.json", "layout": "s1"}]})", "estimate.claim_level_veh_per_km"},
      {R"({"task": "estimate", "output": "r.csv", "estimate": {"run": "componentwise", "projection": true},
           "items": [{"scenario": "small.json", "layout": "s1"}]})", "estimate.projection"},
      {R"({"task": "estimate", "output": "r.csv", "estimate": {"run": "componentwise", "componentwise_window": -2},
           "items": [{"scenario": "small.json", "layout": "s1"}]})", "estimate.componentwise_window"},
  });
}

BOOST_AUTO_TEST_SUITE_END()
