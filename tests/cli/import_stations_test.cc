// `rampart import stations` then `rampart estimate` (docs/file-formats.md, "Station CSV"):
// a PeMS-style 30 s station file with a missing lane, unhealthy lanes and a station with no
// healthy lane goes through the estimator, every dropped reading counted.
#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_sandbox.h"

namespace rt = rampart::testing;

namespace {

// The paper's case study (10 sections of 200 m, T = 1 s), 120 steps. Stations at postmile
// 0.1 mi (161 m: section 1), 0.7 mi (1127 m: section 6), an off-ramp near section 8's end.
std::string StationCsv() {
  std::string s = "time_s,station,postmile_mi,type,lane_1_flow,lane_1_occupancy,lane_1_speed_mph,lane_1_observed,"
                  "lane_2_flow,lane_2_occupancy,lane_2_speed_mph,lane_2_observed\n";
  for (int t = 0; t < 120; t += 30) {
    // Station A: two healthy lanes, except lane 2 missing at t = 30 and standing over its
    // loop at t = 90 (occupancy 0.8: 0.16 veh/m over 5 m, above a queue's 1 / 7.5 m).
    const std::string lane2 = t == 30 ? std::string(",,,") : t == 90 ? "0,0.8,0,100" : "6,0.07,58,100";
    s += std::to_string(t) + ",A,0.1,ML,5,0.05,60,100," + lane2 + "\n";
    // Station B: lane 2 unhealthy (observed 0) always; lane 1 unhealthy at t = 60 too.
    s += std::to_string(t) + ",B,0.7,ML,4,0.04,61," + (t == 60 ? "0" : "100") + ",4,0.9,61,0\n";
    // Station C: an off-ramp, flow and speed only (no occupancy).
    s += std::to_string(t) + ",C,0.99,FR,3,,40,100,,,,\n";
  }
  return s;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(import_stations_test)

BOOST_AUTO_TEST_CASE(station_file_goes_through_estimate_with_drops_counted) {
  rt::Sandbox box;
  const char* src = std::getenv("RAMPART_SOURCE_DIR");
  BOOST_TEST_REQUIRE(src != nullptr);
  const std::string scenario = std::string(src) + "/examples/paper_case_study/scenario.json";
  rt::WriteText(box.dir / "stations.csv", StationCsv());
  const rt::CliResult imp =
      box.Run("import stations --data stations.csv --scenario '" + scenario + "' --out st --quiet");
  BOOST_TEST_REQUIRE(imp.exit_code == 0, imp.err);
  const nlohmann::json rep = nlohmann::json::parse(rt::ReadText(box.dir / "st" / "stations.json"));
  // Lane counts: A 8 lane slots, 1 missing; B 8 present, 4 + 1 unhealthy; C 4 from flow/speed, 4 missing.
  BOOST_TEST(rep["dropped"]["lanes_missing"].get<int>() == 1 + 4);
  BOOST_TEST(rep["dropped"]["lanes_unhealthy"].get<int>() == 5);
  BOOST_TEST(rep["dropped"]["station_readings_flagged"].get<int>() == 1);
  BOOST_TEST(rep["lanes_from_flow_speed"].get<int>() == 4);
  const std::string meas = rt::ReadText(box.dir / "st" / "measurements.csv");
  // Section 1 at step 30 (A's first reading, lanes 0.05 and 0.07 over 5 m, one lane):
  // 1 x mean(0.01, 0.014) = 0.012 veh/m.
  BOOST_TEST(rt::Contains(meas, "\n30,30,0.012"), meas.substr(0, 400));
  // At t = 90 lane 2 is capped (model::LoopDensity): 1 x mean(0.01, 1 / 7.5), counted.
  BOOST_TEST(rep["lanes_saturated"].get<int>() == 1);
  BOOST_TEST(rt::Contains(meas, "\n120,120,0.0716666"), meas.substr(0, 2000));

  // Estimate with the UKF on these readings: every skipped reading is counted by reason.
  const rt::CliResult est = box.Run("estimate --filter ukf --scenario st/scenario.json --measurements "
                                    "st/measurements.csv --out est");
  BOOST_TEST_REQUIRE(est.exit_code == 0, est.err);
  const nlohmann::json sum = nlohmann::json::parse(rt::ReadText(box.dir / "est" / "summary.json"));
  const nlohmann::json& by = sum["readings"]["by_reason"];
  BOOST_TEST_MESSAGE(sum["readings"].dump());
  BOOST_TEST(by["flagged"].get<int>() == 30);        // B's t = 60 reading, held 30 steps
  BOOST_TEST(by["missing_value"].get<int>() >= 90);  // before the first readings arrive, and stale
  BOOST_TEST(sum["readings"]["used"].get<int>() > 0);

  // Bad input: a period that is not a multiple of T... (T = 1 s: 30.5 s apart), exit 2, nothing written.
  rt::WriteText(box.dir / "bad.csv", "time_s,station,postmile_mi,type,lane_1_occupancy\n0,A,0.1,ML,0.1\n30.5,A,0.1,ML,0.1\n");
  const rt::CliResult bad = box.Run("import stations --data bad.csv --scenario '" + scenario + "' --out badout");
  BOOST_TEST(bad.exit_code == 2);
  BOOST_TEST(rt::Contains(bad.err, "bad.csv"), bad.err);
  BOOST_TEST(!std::filesystem::exists(box.dir / "badout"));
  // Overlapping stations: two mainline stations in section 1.
  rt::WriteText(box.dir / "two.csv", "time_s,station,postmile_mi,type,lane_1_occupancy\n0,A,0.01,ML,0.1\n0,B,0.05,ML,0.1\n");
  const rt::CliResult two = box.Run("import stations --data two.csv --scenario '" + scenario + "' --out twoout");
  BOOST_TEST(two.exit_code == 2);
  BOOST_TEST(rt::Contains(two.err, "overlapping stations"), two.err);
}

BOOST_AUTO_TEST_SUITE_END()
