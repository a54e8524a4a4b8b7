// A gain file with a regime schedule through the program (docs/file-formats.md, "gain file",
// schedule): check-gains derives every class gain and refuses an edited one (exit 3, field
// named), a malformed schedule is bad input for check-gains and estimate (exit 2, file and
// field named, nothing written), and estimate selects L0 where no section is above its key
// threshold (the estimates are the unscheduled file's) and a class's gain where one is.
#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/cli_sandbox.h"
#include "cli/small_gains.h"
#include "rampart/model/gain_schedule.h"

using json = nlohmann::json;
using rampart::testing::CliResult;
using rampart::testing::Contains;
using rampart::testing::ExpectBadInput;
using rampart::testing::MakeGains;
using rampart::testing::ReadText;
using rampart::testing::RunOk;
using rampart::testing::Sandbox;
using rampart::testing::WriteEditedGains;
namespace rm = rampart::model;

namespace {

Eigen::MatrixXd ScheduleCliMatrix(const json& rows) {
  Eigen::MatrixXd m(rows.size(), rows[0].size());
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t j = 0; j < rows[i].size(); ++j) m(i, j) = rows[i][j].get<double>();
  return m;
}

json ScheduleCliRows(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (int i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

/// gains.json (3 sections, 2 ramps, 4 sensors) with a schedule of two classes, {3} and
/// {1, 2, 3}, thresholds at the region's bound (f = 0), each gain derived as check-gains
/// derives it: scheduled.json.
void AddSchedule(json& g) {
  const Eigen::MatrixXd C = ScheduleCliMatrix(g["C"]), L0 = ScheduleCliMatrix(g["L"]);
  rm::GainSchedule s;
  s.num_sections = 3;
  s.process_noise_variance = 1e-6;
  s.measurement_noise_variance = 1e-5;
  s.correction_interval_steps = 1;
  s.kalman_rows_margin = -1;
  json classes = json::array();
  for (const std::vector<int>& sections : {std::vector<int>{3}, std::vector<int>{1, 2, 3}}) {
    rm::GainSchedule::Class c;
    c.congested_sections = sections;
    c.jacobian = 0.9 * Eigen::MatrixXd::Identity(5, 5);
    c.jacobian(1, 0) = 0.05;
    Eigen::MatrixXd L;
    BOOST_REQUIRE(rm::ScheduledClassGain(s, c, L0, C, &L));
    classes.push_back({{"congested_sections", sections},
                       {"training_steps", 10},
                       {"jacobian", ScheduleCliRows(c.jacobian)},
                       {"L", ScheduleCliRows(L)}});
  }
  json upper = json::array();
  for (int i = 0; i < 3; ++i) upper.push_back(g["region"]["upper"][i]);
  g["schedule"] = {{"num_sections", 3},
                   {"process_noise_variance", 1e-6},
                   {"measurement_noise_variance", 1e-5},
                   {"correction_interval_steps", 1},
                   {"kalman_rows_margin", -1},
                   {"key_threshold_fraction", 0.0},
                   {"key_thresholds_veh_per_m", upper},
                   {"classes", classes}};
}

}  // namespace

BOOST_AUTO_TEST_SUITE(gain_schedule_cli_test)

BOOST_AUTO_TEST_CASE(check_gains_derives_the_schedule_and_refuses_edits) {
  Sandbox box;
  MakeGains(box);
  WriteEditedGains(box, "scheduled.json", AddSchedule);
  CliResult r = box.Run("check-gains scheduled.json");
  BOOST_TEST(r.exit_code == 0, r.out << r.err);
  BOOST_TEST(Contains(r.out, "schedule: the gains of its 2 classes"), r.out);
  struct Edit {
    std::string name, expected;
    void (*edit)(json&);
  };
  const Edit edits[] = {
      {"gain", "MISMATCH: schedule.classes[2].L[",
       [](json& g) { g["schedule"]["classes"][1]["L"][0][0] = g["schedule"]["classes"][1]["L"][0][0].get<double>() + 1e-3; }},
      {"jacobian", "MISMATCH: schedule.classes[1].L[",
       [](json& g) { g["schedule"]["classes"][0]["jacobian"][2][2] = 0.5; }},
      {"variance", "MISMATCH: schedule.classes[1].L[", [](json& g) { g["schedule"]["process_noise_variance"] = 1e-4; }},
      {"threshold", "MISMATCH: schedule.key_thresholds_veh_per_m[2]",
       [](json& g) { g["schedule"]["key_thresholds_veh_per_m"][1] = 0.0; }},
  };
  for (const Edit& e : edits) {
    WriteEditedGains(box, e.name + ".json", [&](json& g) {
      AddSchedule(g);
      e.edit(g);
    });
    r = box.Run("check-gains " + e.name + ".json");
    BOOST_TEST(r.exit_code == 3, e.name << ": exit " << r.exit_code << "\n" << r.out << r.err);
    BOOST_TEST(Contains(r.out, e.expected), e.name << ": no '" << e.expected << "' in\n" << r.out);
  }
}

BOOST_AUTO_TEST_CASE(bad_schedule_is_bad_input_with_nothing_written) {
  Sandbox box;
  MakeGains(box);
  BOOST_TEST_REQUIRE(box.Run("simulate --scenario small.json --steps 40 --out sim").exit_code == 0);
  WriteEditedGains(box, "bad.json", [](json& g) {
    AddSchedule(g);
    g["schedule"]["classes"][0]["congested_sections"] = {4};
  });
  const int entries = box.Entries();
  ExpectBadInput(box, "check-gains bad.json", {"bad.json", "schedule.classes[1].congested_sections[1]"}, entries);
  ExpectBadInput(box,
                 "estimate --gains bad.json --measurements sim/measurements.csv --inputs sim/inputs.csv --out est",
                 {"bad.json", "schedule.classes[1].congested_sections[1]"}, entries);
  BOOST_TEST(!box.Exists("est"));
}

// The small scenario stays uncongested: the scheduled file's observer runs L0 at every step
// (its estimates are the unscheduled file's, no class gain applied). With the key's
// thresholds edited to 0 (every section "congested", a file the recheck refuses, run with
// --allow-uncertified) the class {1, 2, 3} is chosen at every correction.
BOOST_AUTO_TEST_CASE(estimate_selects_l0_on_the_region_and_a_class_outside) {
  Sandbox box;
  MakeGains(box);
  BOOST_TEST_REQUIRE(box.Run("simulate --scenario small.json --steps 60 --out sim").exit_code == 0);
  WriteEditedGains(box, "scheduled.json", AddSchedule);
  WriteEditedGains(box, "forced.json", [](json& g) {
    AddSchedule(g);
    for (json& t : g["schedule"]["key_thresholds_veh_per_m"]) t = 0.0;
  });
  const std::string data = " --measurements sim/measurements.csv --inputs sim/inputs.csv --filter observer --quiet";
  RunOk(box, "estimate --gains gains.json --out plain" + data);
  RunOk(box, "estimate --gains scheduled.json --out scheduled" + data);
  BOOST_TEST(ReadText(box.dir / "plain/estimates_observer.csv") == ReadText(box.dir / "scheduled/estimates_observer.csv"));
  json summary = json::parse(ReadText(box.dir / "scheduled/summary.json"));
  BOOST_TEST(summary["observer"]["scheduled_gain_steps"].get<long long>() == 0);
  const CliResult refused = box.Run("estimate --gains forced.json --out forced" + data);
  BOOST_TEST(refused.exit_code == 3, refused.out << refused.err);
  RunOk(box, "estimate --gains forced.json --allow-uncertified --out forced" + data);
  summary = json::parse(ReadText(box.dir / "forced/summary.json"));
  // Every correction step (a step with a reading; the simulation's noise puts some ramp
  // readings below 0, which are skipped) uses the class gain.
  const long long scheduled_steps = summary["observer"]["scheduled_gain_steps"].get<long long>();
  BOOST_TEST((scheduled_steps >= 55 && scheduled_steps <= 60), "scheduled gain steps " << scheduled_steps);
  BOOST_TEST(ReadText(box.dir / "plain/estimates_observer.csv") != ReadText(box.dir / "forced/estimates_observer.csv"));
}

BOOST_AUTO_TEST_SUITE_END()
