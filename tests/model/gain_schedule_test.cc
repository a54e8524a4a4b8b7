// The regime-scheduled gain (include/rampart/model/gain_schedule.h): the lifted steady-state
// Kalman gain against the scalar Riccati equation solved by hand, the run-time selection
// (L0 on the region, exact class, nearest class, ties, no class), the rows margin, and the
// gain file's round trip with a schedule and the reader's refusals (file and field named).
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include <boost/test/unit_test.hpp>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "rampart/model/gain_file.h"
#include "rampart/model/gain_schedule.h"
#include "rampart/model/input_error.h"

namespace rm = rampart::model;
namespace fs = std::filesystem;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

/// Three sections, one sensor on section 3: a schedule of `classes` (each its congested
/// sections) with gains whose every entry is the class index + 1, L0 all zero.
rm::GainFile ScheduledThreeCells(const std::vector<std::vector<int>>& classes) {
  rm::GainFile g;
  g.formulation = "derived";
  g.C = MatrixXd::Zero(1, 3);
  g.C(0, 2) = 1.0;
  g.L = MatrixXd::Zero(3, 1);
  g.P = MatrixXd::Identity(3, 3);
  g.Y = g.L;
  g.A = MatrixXd::Identity(3, 3);
  g.Bw = MatrixXd::Identity(3, 4);
  g.Dw = MatrixXd::Zero(1, 4);
  g.Z = 0.1 * MatrixXd::Identity(3, 3);
  g.alpha = 0.05;
  g.mu1 = 1.0;
  g.region.name = "uncongested";
  g.region.lower = VectorXd::Zero(3);
  g.region.upper = VectorXd::Constant(3, 0.03);
  g.schedule.num_sections = 3;
  g.schedule.process_noise_variance = 1e-6;
  g.schedule.measurement_noise_variance = 1e-5;
  g.schedule.correction_interval_steps = 30;
  g.schedule.kalman_rows_margin = 1;
  g.schedule.key_thresholds = g.region.upper;
  for (size_t c = 0; c < classes.size(); ++c) {
    rm::GainSchedule::Class k;
    k.congested_sections = classes[c];
    k.training_steps = 100 - static_cast<int>(c);
    k.jacobian = 0.9 * MatrixXd::Identity(3, 3);
    k.L = MatrixXd::Constant(3, 1, static_cast<double>(c + 1));
    g.schedule.classes.push_back(k);
  }
  return g;
}

/// ScheduledThreeCells without classes, in the fitted form (radius 1): section 2's row is
/// 5 when only section 2 is congested (pattern 0b010) and 6 when sections 2 and 3 are
/// (0b110); section 3's row is 7 when sections 2 and 3 are (pattern 0b011: sections 2, 3).
rm::GainFile FittedThreeCells() {
  rm::GainFile g = ScheduledThreeCells({});
  g.schedule.neighbourhood_radius = 1;
  g.schedule.regularisation = 0.1;
  g.schedule.fit_iterations = 2;
  auto row = [](int section, int pattern, double value) {
    rm::GainSchedule::RowGain r;
    r.section = section;
    r.pattern = pattern;
    r.training_steps = 40;
    r.l = Eigen::RowVectorXd::Constant(1, value);
    return r;
  };
  g.schedule.row_gains = {row(2, 0b010, 5.0), row(2, 0b110, 6.0), row(3, 0b011, 7.0)};
  return g;
}

fs::path ScheduleTempFile(const std::string& stem) {
  return fs::temp_directory_path() / ("rampart_schedule_" + stem + "_" + std::to_string(::getpid()) + ".json");
}

/// The reader's message for `text` ("" when it reads).
std::string ReadMessage(const std::string& stem, const std::string& text) {
  const fs::path path = ScheduleTempFile(stem);
  std::ofstream(path) << text;
  std::string message;
  try {
    rm::ReadGainFile(path.string());
  } catch (const rampart::InputError& e) {
    message = e.what();
  }
  fs::remove(path);
  return message;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(gain_schedule_test)

// Scalar x+ = x + w, y = x + v, one reading per step: P = P r / (P + r) + q, so
// P^2 - q P - q r = 0, P = (q + sqrt(q^2 + 4 q r)) / 2 and L = J P / (P + r) (by hand).
BOOST_AUTO_TEST_CASE(scalar_kalman_gain_matches_the_riccati_root) {
  const double q = 1e-6, r = 1e-5;
  const double p = 0.5 * (q + std::sqrt(q * q + 4.0 * q * r));
  MatrixXd L;
  BOOST_REQUIRE(rm::SteadyStateKalmanGain(MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1), q, r, 1, &L));
  BOOST_TEST(L(0, 0) == p / (p + r), boost::test_tools::tolerance(1e-8));
  // Lifted over H = 4 steps of J = 0.5: Phi = 1/16, Q_H = q (1 + 1/4 + 1/16 + 1/64); the
  // prior solves P = Phi^2 P r / (P + r) + Q_H, the gain is J P / (P + r).
  const double phi2 = std::pow(0.5, 8), qh = q * (1.0 + 0.25 + 0.0625 + 0.015625);
  // P^2 + (r - phi2 r - qh) P - qh r = 0
  const double b = r - phi2 * r - qh, p4 = 0.5 * (-b + std::sqrt(b * b + 4.0 * qh * r));
  BOOST_REQUIRE(rm::SteadyStateKalmanGain(MatrixXd::Constant(1, 1, 0.5), MatrixXd::Identity(1, 1), q, r, 4, &L));
  BOOST_TEST(L(0, 0) == 0.5 * p4 / (p4 + r), boost::test_tools::tolerance(1e-8));
  // No gain for impossible variances or an interval below 1.
  BOOST_TEST(!rm::SteadyStateKalmanGain(MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1), 0.0, r, 1, &L));
  BOOST_TEST(!rm::SteadyStateKalmanGain(MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1), q, r, 0, &L));
}

BOOST_AUTO_TEST_CASE(selection_l0_on_the_region_exact_nearest_and_ties) {
  const rm::GainFile g = ScheduledThreeCells({{2}, {2, 3}, {1}});
  const rm::GainSelector sel(g.L, g.region.upper, g.schedule);
  int chosen = 7;
  MatrixXd workspace;
  auto pick = [&](double a, double b, double c) {
    const MatrixXd& L = sel.Select(Eigen::Vector3d(a, b, c), &workspace, &chosen);
    return L(0, 0);
  };
  BOOST_TEST(pick(0.01, 0.02, 0.03) == 0.0);  // on the upper bound: not congested, L0
  BOOST_TEST(chosen == -1);
  BOOST_TEST(pick(0.01, 0.05, 0.02) == 1.0);  // {2}
  BOOST_TEST(chosen == 0);
  BOOST_TEST(pick(0.01, 0.05, 0.05) == 2.0);  // {2, 3}
  BOOST_TEST(chosen == 1);
  BOOST_TEST(pick(0.05, 0.02, 0.02) == 3.0);  // {1}
  BOOST_TEST(chosen == 2);
  // {3} is not designed: {2, 3} is at distance 1, {2} and {1} at 2.
  BOOST_TEST(pick(0.01, 0.02, 0.05) == 2.0);
  // {1, 2} is at distance 1 from {2} and from {1} ({2, 3} is 2 away): the first, {2}, wins the tie.
  BOOST_TEST(pick(0.05, 0.05, 0.02) == 1.0);
  // Without classes the gain is L0 whatever the estimate.
  rm::GainFile none = g;
  none.schedule.classes.clear();
  const rm::GainSelector empty(none.L, none.region.upper, none.schedule);
  BOOST_TEST(empty.Select(Eigen::Vector3d(0.05, 0.05, 0.05), &workspace, &chosen)(0, 0) == 0.0);
  BOOST_TEST(chosen == -1);
}

// Rows margin m: the Kalman gain's rows on sections first - m .. last + m, L0's elsewhere.
BOOST_AUTO_TEST_CASE(rows_margin_keeps_l0_away_from_the_queue) {
  rm::GainSchedule s;
  s.num_sections = 5;
  s.process_noise_variance = 1e-6;
  s.measurement_noise_variance = 1e-5;
  s.correction_interval_steps = 3;
  MatrixXd C = MatrixXd::Zero(1, 5);
  C(0, 4) = 1.0;
  rm::GainSchedule::Class c;
  c.congested_sections = {4};
  c.jacobian = 0.8 * MatrixXd::Identity(5, 5);
  c.jacobian.diagonal(1).setConstant(0.1);  // each section reads its downstream neighbour
  const MatrixXd L0 = MatrixXd::Constant(5, 1, -1.0);
  MatrixXd all, near;
  s.kalman_rows_margin = -1;
  BOOST_REQUIRE(rm::ScheduledClassGain(s, c, L0, C, &all));
  s.kalman_rows_margin = 1;
  BOOST_REQUIRE(rm::ScheduledClassGain(s, c, L0, C, &near));
  for (int i : {0, 1}) BOOST_TEST(near(i, 0) == -1.0);
  for (int i : {2, 3, 4}) BOOST_TEST(near(i, 0) == all(i, 0));
  BOOST_TEST(all(3, 0) > 0.0);  // information travels upstream from the reading at section 5
}

BOOST_AUTO_TEST_CASE(json_round_trip_keeps_the_schedule) {
  const rm::GainFile g = ScheduledThreeCells({{2}, {2, 3}});
  const fs::path path = ScheduleTempFile("round_trip");
  std::ofstream(path) << rm::EncodeGainJson(g);
  const rm::GainFile back = rm::ReadGainFile(path.string());
  fs::remove(path);
  BOOST_REQUIRE(back.schedule.present());
  BOOST_TEST(back.schedule.num_sections == 3);
  BOOST_TEST(back.schedule.process_noise_variance == 1e-6);
  BOOST_TEST(back.schedule.measurement_noise_variance == 1e-5);
  BOOST_TEST(back.schedule.correction_interval_steps == 30);
  BOOST_TEST(back.schedule.kalman_rows_margin == 1);
  BOOST_TEST((back.schedule.key_thresholds - g.region.upper).cwiseAbs().maxCoeff() == 0.0);
  BOOST_REQUIRE(back.schedule.classes.size() == 2u);
  BOOST_TEST(back.schedule.classes[1].congested_sections == std::vector<int>({2, 3}));
  BOOST_TEST(back.schedule.classes[1].training_steps == 99);
  BOOST_TEST((back.schedule.classes[1].jacobian - g.schedule.classes[1].jacobian).cwiseAbs().maxCoeff() == 0.0);
  BOOST_TEST((back.schedule.classes[1].L - g.schedule.classes[1].L).cwiseAbs().maxCoeff() == 0.0);
  // A file without a schedule reads without one (the meaning of older files).
  rm::GainFile plain = g;
  plain.schedule = {};
  std::ofstream(path) << rm::EncodeGainJson(plain);
  BOOST_TEST(!rm::ReadGainFile(path.string()).schedule.present());
  BOOST_TEST(rm::EncodeGainJson(plain).find("\"schedule\"") == std::string::npos);
  fs::remove(path);
  // The .mat carries the classes' gains side by side.
  BOOST_TEST(rm::EncodeGainMat(g).find("schedule_L") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(reader_names_the_bad_schedule_field) {
  const nlohmann::json good = nlohmann::json::parse(rm::EncodeGainJson(ScheduledThreeCells({{2}, {2, 3}})));
  struct Case {
    std::string stem, field;
    std::function<void(nlohmann::json&)> edit;
  };
  const std::vector<Case> cases = {
      {"sections", "schedule.num_sections", [](nlohmann::json& s) { s["num_sections"] = 4; }},
      {"q", "schedule.process_noise_variance", [](nlohmann::json& s) { s["process_noise_variance"] = -1.0; }},
      {"interval", "schedule.correction_interval_steps", [](nlohmann::json& s) { s["correction_interval_steps"] = 0; }},
      {"margin", "schedule.kalman_rows_margin", [](nlohmann::json& s) { s["kalman_rows_margin"] = -2; }},
      {"empty", "schedule.classes", [](nlohmann::json& s) { s["classes"] = nlohmann::json::array(); }},
      {"order", "schedule.classes[2].congested_sections[2]",
       [](nlohmann::json& s) { s["classes"][1]["congested_sections"] = {3, 2}; }},
      {"twice", "schedule.classes[2].congested_sections",
       [](nlohmann::json& s) { s["classes"][1]["congested_sections"] = {2}; }},
      {"shape", "schedule.classes[1].L", [](nlohmann::json& s) { s["classes"][0]["L"] = {{1.0}}; }},
      {"jacobian", "schedule.classes[1].jacobian[2][3]",
       [](nlohmann::json& s) { s["classes"][0]["jacobian"][1][2] = "x"; }},
  };
  for (const Case& c : cases) {
    nlohmann::json g = good;
    c.edit(g["schedule"]);
    const std::string message = ReadMessage(c.stem, g.dump());
    BOOST_TEST(message.find("field '" + c.field + "'") != std::string::npos, c.stem << ": " << message);
    BOOST_TEST(message.find(ScheduleTempFile(c.stem).string()) != std::string::npos, c.stem << ": " << message);
  }
  nlohmann::json switched = good;
  switched["formulation"] = "switched";
  BOOST_TEST(ReadMessage("switched", switched.dump()).find("field 'schedule'") != std::string::npos);
}

// The fitted form: each section's row from its local pattern, L0's row where the file has
// none and always in free flow (pattern 0), the gain L0 itself when no row is fitted's.
BOOST_AUTO_TEST_CASE(fitted_rows_follow_the_local_pattern) {
  BOOST_TEST(rm::LocalPattern(0b110, 2, 1, 3) == 0b110);  // sections 1..3 of key {2, 3}: bits 1, 2
  BOOST_TEST(rm::LocalPattern(0b110, 3, 1, 3) == 0b011);  // sections 2..4: 2, 3 set, 4 outside
  BOOST_TEST(rm::LocalPattern(0b001, 1, 1, 3) == 0b010);  // section 0 outside, section 1 set
  BOOST_TEST(rm::LocalPattern(0b100, 1, 0, 3) == 0);
  const rm::GainFile g = FittedThreeCells();
  const rm::GainSelector sel(g.L, g.region.upper, g.schedule);
  MatrixXd workspace;
  int chosen = 7;
  const MatrixXd& free = sel.Select(Eigen::Vector3d(0.03, 0.03, 0.03), &workspace, &chosen);
  BOOST_TEST(&free == &g.L);  // on the upper bound: L0 itself
  BOOST_TEST(chosen == -1);
  MatrixXd L = sel.Select(Eigen::Vector3d(0.01, 0.05, 0.02), &workspace, &chosen);  // {2}
  BOOST_TEST(L(0, 0) == 0.0);  // section 1: pattern 0b100, not fitted
  BOOST_TEST(L(1, 0) == 5.0);
  BOOST_TEST(L(2, 0) == 0.0);  // section 3: pattern 0b001, not fitted
  BOOST_TEST(chosen == 0);
  L = sel.Select(Eigen::Vector3d(0.01, 0.05, 0.05), &workspace, &chosen);  // {2, 3}
  BOOST_TEST(L(0, 0) == 0.0);
  BOOST_TEST(L(1, 0) == 6.0);
  BOOST_TEST(L(2, 0) == 7.0);
  BOOST_TEST(chosen == 1);
  // {1}: no section's pattern is fitted, so L0 (not the workspace of the last call).
  const MatrixXd& none = sel.Select(Eigen::Vector3d(0.05, 0.02, 0.02), &workspace, &chosen);
  BOOST_TEST(&none == &g.L);
  BOOST_TEST(chosen == -1);
}

BOOST_AUTO_TEST_CASE(fitted_rows_round_trip_and_the_reader_names_bad_fields) {
  const rm::GainFile g = FittedThreeCells();
  const fs::path path = ScheduleTempFile("fitted_round_trip");
  std::ofstream(path) << rm::EncodeGainJson(g);
  const rm::GainFile back = rm::ReadGainFile(path.string());
  fs::remove(path);
  BOOST_REQUIRE(back.schedule.fitted());
  BOOST_TEST(back.schedule.classes.empty());
  BOOST_TEST(back.schedule.neighbourhood_radius == 1);
  BOOST_TEST(back.schedule.regularisation == 0.1);
  BOOST_TEST(back.schedule.fit_iterations == 2);
  BOOST_REQUIRE(back.schedule.row_gains.size() == 3u);
  BOOST_TEST(back.schedule.row_gains[1].section == 2);
  BOOST_TEST(back.schedule.row_gains[1].pattern == 0b110);
  BOOST_TEST(back.schedule.row_gains[1].training_steps == 40);
  BOOST_TEST(back.schedule.row_gains[2].l(0) == 7.0);
  BOOST_TEST(rm::EncodeGainMat(g).find("schedule_row_gains") != std::string::npos);
  const nlohmann::json good = nlohmann::json::parse(rm::EncodeGainJson(g));
  struct Case {
    std::string stem, field;
    std::function<void(nlohmann::json&)> edit;
  };
  const std::vector<Case> cases = {
      {"radius", "schedule.neighbourhood_radius", [](nlohmann::json& s) { s["neighbourhood_radius"] = 3; }},
      {"lambda", "schedule.regularisation", [](nlohmann::json& s) { s["regularisation"] = -1.0; }},
      {"rows", "schedule.row_gains", [](nlohmann::json& s) { s["row_gains"] = nlohmann::json::array(); }},
      {"section", "schedule.row_gains[1].section", [](nlohmann::json& s) { s["row_gains"][0]["section"] = 4; }},
      {"free", "schedule.row_gains[1].pattern", [](nlohmann::json& s) { s["row_gains"][0]["pattern"] = 0; }},
      {"pattern", "schedule.row_gains[1].pattern", [](nlohmann::json& s) { s["row_gains"][0]["pattern"] = 8; }},
      {"order", "schedule.row_gains[2].pattern", [](nlohmann::json& s) { s["row_gains"][1]["pattern"] = 0b010; }},
      {"width", "schedule.row_gains[3].l", [](nlohmann::json& s) { s["row_gains"][2]["l"] = {1.0, 2.0}; }},
      {"entry", "schedule.row_gains[3].l[1]", [](nlohmann::json& s) { s["row_gains"][2]["l"][0] = "x"; }},
      {"both", "schedule.classes", [](nlohmann::json& s) { s["classes"] = nlohmann::json::array(); }},
  };
  for (const Case& c : cases) {
    nlohmann::json edited = good;
    c.edit(edited["schedule"]);
    const std::string message = ReadMessage(c.stem, edited.dump());
    BOOST_TEST(message.find("field '" + c.field + "'") != std::string::npos, c.stem << ": " << message);
  }
}

BOOST_AUTO_TEST_SUITE_END()
