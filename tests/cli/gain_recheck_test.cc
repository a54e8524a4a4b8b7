// The recheck that derives, never trusts (docs/verification.md, "What is rechecked on
// load"), through the program (RAMPART_CLI): every tampering of a certified gain file
// that the hostile-input campaign found accepted is refused by `check-gains` (exit 3,
// the first mismatch named; exit 2 for an impossible value or an unknown version), and
// `verify`, `compare`, `estimate` and `lipschitz` refuse the file (exit 3) unless
// --allow-uncertified is given, which prints a warning and runs it.
#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_sandbox.h"
#include "cli/small_gains.h"

using json = nlohmann::json;
using rampart::testing::CliResult;
using rampart::testing::Contains;
using rampart::testing::MakeGains;
using rampart::testing::Sandbox;
using rampart::testing::WriteEditedGains;
using rampart::testing::WriteSmallScenario;

namespace {

struct Tampering {
  std::string name;
  std::function<void(json&)> edit;
  int exit_code;         ///< of check-gains
  std::string expected;  ///< in check-gains' output (stdout and stderr)
};

void Scale(json& m, double factor) {
  for (json& row : m)
    for (json& v : row) v = v.get<double>() * factor;
}

void Zero(json& m) { Scale(m, 0.0); }

/// Writes each tampered copy of the sandbox's gain file and checks what check-gains says.
void CheckTamperings(const Sandbox& box, const std::vector<Tampering>& tamperings) {
  for (const Tampering& t : tamperings) {
    const std::string file = t.name + ".json";
    WriteEditedGains(box, file, t.edit);
    const CliResult r = box.Run("check-gains " + file);
    BOOST_TEST(r.exit_code == t.exit_code, t.name << ": exit " << r.exit_code << "\n" << r.out << r.err);
    BOOST_TEST(Contains(r.out + r.err, t.expected), t.name << ": no '" << t.expected << "' in\n" << r.out << r.err);
  }
}

/// The embedded scenario with `sections` sections and no ramps (the gain file's matrices
/// are for 5 states: 3 sections and 2 ramps).
void SwapScenario(json& g, int sections) {
  json& s = g["scenario"];
  s["network"]["num_sections"] = sections;
  s["network"]["on_ramp_sections"] = json::array();
  s["network"]["off_ramp_sections"] = json::array();
  s["sensors"]["on_ramps"] = json::array();
  s["sensors"]["off_ramps"] = json::array();
}

std::vector<Tampering> Tamperings() {
  return {
      // The campaign's case: the box widened to [0, rho_m], named "full", certificate untouched.
      {"region_widened_named_full",
       [](json& g) {
         g["region"]["name"] = "full";
         for (json& u : g["region"]["upper"]) u = 0.1333;
       },
       3, "MISMATCH: region.allowed"},
      // The same with every branch allowed (the multiplier structure no longer fits).
      {"region_widened_all_branches",
       [](json& g) {
         g["region"]["name"] = "wide";
         for (json& u : g["region"]["upper"]) u = 0.1333;
         g["region"].erase("allowed");
       },
       3, "MISMATCH"},
      {"bw_zeroed", [](json& g) { Zero(g["Bw"]); }, 3, "Bw["},
      {"dw_zeroed", [](json& g) { Zero(g["Dw"]); }, 3, "Dw["},
      {"bw_and_dw_zeroed",
       [](json& g) {
         Zero(g["Bw"]);
         Zero(g["Dw"]);
       },
       3, "Bw["},
      {"z_zeroed", [](json& g) { Zero(g["Z"]); }, 3, "Z"},
      {"z_not_scalar", [](json& g) { g["Z"][1][1] = 0.5; }, 3, "Z[2][2]"},
      {"c_changed",
       [](json& g) {
         g["C"][0][0] = 0.0;
         g["C"][0][1] = 1.0;
       },
       3, "C[1]"},
      {"a_half_identity_source_identity", [](json& g) { Scale(g["A"], 0.5); }, 3, "A[1][1]"},
      {"l_scaled_by_10", [](json& g) { Scale(g["L"], 10.0); }, 3, "Y["},
      {"l_and_y_scaled_by_10",
       [](json& g) {
         Scale(g["L"], 10.0);
         Scale(g["Y"], 10.0);
       },
       3, "certificate FAILS"},
      {"alpha_1_5", [](json& g) { g["alpha"] = 1.5; }, 2, "alpha"},
      {"alpha_raised", [](json& g) { g["alpha"] = 0.5; }, 3, "certificate FAILS"},
      {"alpha_lowered", [](json& g) { g["alpha"] = g["alpha"].get<double>() * 0.5; }, 3, "VIOLATED"},
      {"mu_cut_to_0_1", [](json& g) { g["mu"] = 0.1; }, 3, "certificate FAILS"},
      {"mu0_mu2_cut_consistently",
       [](json& g) {
         const double f = 0.1 / g["mu"].get<double>();
         g["mu0"] = g["mu0"].get<double>() * f * f;
         g["mu2"] = g["mu2"].get<double>() * f * f;
         g["mu"] = 0.1;
         g["mu0_normalised"] = g["mu0"].get<double>() * g["mu1"].get<double>();
       },
       3, "certificate FAILS"},
      {"scenario_swapped_same_size", [](json& g) { SwapScenario(g, 5); }, 3, "sensor_names[3]"},
      {"scenario_swapped_for_30_states", [](json& g) { SwapScenario(g, 30); }, 3, "MISMATCH: n:"},
      {"version_1_7", [](json& g) { g["version"] = 1.7; }, 2, "version"},
      {"certificate_blocks_edited",
       [](json& g) { g["certificate"]["blocks"][0]["max_eigenvalue"] = -1.0; }, 3, "stored certificate differs"},
  };
}

}  // namespace

BOOST_AUTO_TEST_SUITE(gain_recheck_test)

BOOST_AUTO_TEST_CASE(valid_file_is_certified) {
  Sandbox box;
  MakeGains(box);
  const CliResult r = box.Run("check-gains gains.json");
  BOOST_TEST(r.exit_code == 0, r.out << r.err);
  BOOST_TEST(Contains(r.out, "certificate HOLDS"), r.out);
  BOOST_TEST(Contains(r.out, "derived: multiplier structure"), r.out);
}

// A scenario whose inputs come from a CSV in its own folder, designed into a gain file in
// another folder: the gain file embeds the CSV's text, so check-gains holds there and
// still holds once the CSV is gone (the embedded scenario used to keep the relative path,
// which resolved against the gain file's folder and was refused).
BOOST_AUTO_TEST_CASE(gain_file_beside_the_scenario_folder_rechecks_alone) {
  Sandbox box;
  WriteSmallScenario(box);
  const CliResult sim = box.Run("simulate --scenario small.json --out data --quiet");
  BOOST_TEST_REQUIRE(sim.exit_code == 0, sim.out << sim.err);
  json sc = json::parse(rampart::testing::kSmallScenario);
  sc["inputs"] = {{"csv", "inputs.csv"}};
  rampart::testing::WriteText(box.dir / "data" / "scenario.json", sc.dump(1));
  std::filesystem::create_directory(box.dir / "out");
  const CliResult d = box.Run(
      "design --scenario data/scenario.json --formulation multiplier --region uncongested --out out/g.json");
  BOOST_TEST_REQUIRE(d.exit_code == 0, d.out << d.err);
  const json g = json::parse(rampart::testing::ReadText(box.dir / "out" / "g.json"));
  BOOST_TEST(g["scenario"]["inputs"].contains("csv_text"));
  CliResult r = box.Run("check-gains out/g.json");
  BOOST_TEST(r.exit_code == 0, r.out << r.err);
  std::filesystem::remove(box.dir / "data" / "inputs.csv");
  r = box.Run("check-gains out/g.json");
  BOOST_TEST(r.exit_code == 0, r.out << r.err);
  BOOST_TEST(Contains(r.out, "certificate HOLDS"), r.out);
}

BOOST_AUTO_TEST_CASE(every_tampering_is_refused_by_check_gains) {
  Sandbox box;
  MakeGains(box);
  for (const Tampering& t : Tamperings()) {
    const std::string file = t.name + ".json";
    WriteEditedGains(box, file, t.edit);
    const CliResult r = box.Run("check-gains " + file);
    BOOST_TEST(r.exit_code == t.exit_code, t.name << ": exit " << r.exit_code << "\n" << r.out << r.err);
    BOOST_TEST(Contains(r.out + r.err, t.expected), t.name << ": no '" << t.expected << "' in\n" << r.out << r.err);
  }
}

BOOST_AUTO_TEST_CASE(runs_refuse_a_tampered_file_unless_allowed) {
  Sandbox box;
  MakeGains(box);
  BOOST_TEST_REQUIRE(box.Run("simulate --scenario small.json --steps 30 --out sim").exit_code == 0);
  WriteEditedGains(box, "wide.json", [](json& g) {
    g["region"]["name"] = "full";
    for (json& u : g["region"]["upper"]) u = 0.1333;
  });
  WriteEditedGains(box, "l10.json", [](json& g) { Scale(g["L"], 10.0); });
  const std::string est = " --measurements sim/measurements.csv --inputs sim/inputs.csv --out est --filter observer";
  const std::vector<std::string> runs = {
      "verify --runs 2 --steps 50 --threads 1 --gains ",
      "compare --gains ",
      "lipschitz --samples 50 --local-starts 1 --local-evaluations 20 --gains ",
  };
  for (const std::string& file : {std::string("wide.json"), std::string("l10.json")}) {
    std::vector<std::string> commands = runs;
    commands.push_back("estimate" + est + " --gains ");
    for (const std::string& c : commands) {
      const std::string cmd = c + file;
      CliResult r = box.Run(cmd);
      BOOST_TEST(r.exit_code == 3, cmd << ": exit " << r.exit_code << "\n" << r.out << r.err);
      BOOST_TEST(Contains(r.err, "refused"), cmd << ": " << r.err);
      BOOST_TEST(!box.Exists("est"), cmd);
      r = box.Run(cmd + " --allow-uncertified");
      BOOST_TEST(r.exit_code != 3, cmd << " --allow-uncertified: exit " << r.exit_code << "\n" << r.err);
      BOOST_TEST(r.exit_code != 2, cmd << " --allow-uncertified: exit " << r.exit_code << "\n" << r.err);
      BOOST_TEST(Contains(r.err, "warning"), cmd << ": " << r.err);
      std::filesystem::remove_all(box.dir / "est");
    }
  }
}

// A design weighted by the protocol's training run (docs/lmi-derivations.md, "Weights
// from data"): the recheck derives the weights again from the embedded scenario, so a
// tampered weight is refused, whether or not Bw was edited to match it.
BOOST_AUTO_TEST_CASE(tampered_noise_weights_are_refused) {
  Sandbox box;
  json s = json::parse(rampart::testing::kSmallScenario);
  s["steps"] = 300;
  s["estimation"] = json::parse(R"({"inputs": "measured", "demand_noise_relative": 0.1,
    "demand_bias_relative": 0.05, "split_ratios": "nominal", "split_ratio_variation_relative": 0.2,
    "capacity_fluctuation_relative": 0.1, "process_disturbance_veh_per_m": 0.0002,
    "measurement_noise_std_veh_per_m": 0.001, "sensor_periods_s": [20, 20, 30, 60], "training_seed": 2})");
  rampart::testing::WriteText(box.dir / "small_est.json", s.dump(1));
  CliResult r = box.Run(
      "design --scenario small_est.json --formulation multiplier --region uncongested --weights-from protocol "
      "--weights-horizon 5 --out gains.json");
  BOOST_TEST_REQUIRE(r.exit_code == 0, "design: exit " << r.exit_code << "\n" << r.out << r.err);
  const json g = json::parse(rampart::testing::ReadText(box.dir / "gains.json"));
  BOOST_TEST(g["noise_weights"]["source"] == "protocol");
  BOOST_TEST(g["noise_weights"]["horizon_steps"] == 5);
  r = box.Run("check-gains gains.json");
  BOOST_TEST(r.exit_code == 0, r.out << r.err);
  BOOST_TEST(Contains(r.out, "noise weights from the protocol's training run, seed 2"), r.out);
  const std::vector<Tampering> tamperings = {
      {"weight_doubled", [](json& g) { g["noise_weights"]["model_error_std_veh_per_m"][1] =
                                           2.0 * g["noise_weights"]["model_error_std_veh_per_m"][1].get<double>(); },
       3, "noise_weights.model_error_std"},
      {"sensor_weight_and_dw_edited",
       [](json& g) {
         json& w = g["noise_weights"]["sensor_error_std_veh_per_m"];
         w[0] = 10.0 * w[0].get<double>();
         g["Dw"][0][5] = 10.0 * g["Dw"][0][5].get<double>();
       },
       3, "noise_weights.sensor_error_std"},
      {"training_seed_changed", [](json& g) { g["noise_weights"]["training_seed"] = 3; }, 3,
       "noise_weights.training_seed"},
      {"horizon_changed", [](json& g) { g["noise_weights"]["horizon_steps"] = 1; }, 3, "noise_weights.model_error_std"},
      {"weights_removed", [](json& g) { g.erase("noise_weights"); }, 3, "Bw["},
      {"weight_negative", [](json& g) { g["noise_weights"]["model_error_std_veh_per_m"][0] = -1.0; }, 2,
       "noise_weights.model_error_std_veh_per_m"},
      // A directory source is not re-read by the recheck; Bw is still rebuilt from the weights.
      {"directory_weight_edited",
       [](json& g) {
         g["noise_weights"]["source"] = "directory";
         g["noise_weights"]["directory"] = "train";
         g["noise_weights"]["model_error_std_veh_per_m"][2] = 0.5;
       },
       3, "Bw["},
  };
  CheckTamperings(box, tamperings);
  // Bad input to the design: no estimation section, --weights-periods with the protocol, a missing directory.
  WriteSmallScenario(box);
  for (const std::string& args :
       {std::string("--scenario small.json --weights-from protocol"),
        std::string("--scenario small_est.json --weights-from protocol --weights-periods 20"),
        std::string("--scenario small_est.json --weights-from no_such_dir")}) {
    r = box.Run("design --formulation multiplier --region uncongested --out bad.json " + args);
    BOOST_TEST(r.exit_code == 2, args << ": exit " << r.exit_code << "\n" << r.out << r.err);
    BOOST_TEST(!box.Exists("bad.json"), args);
  }
}

BOOST_AUTO_TEST_CASE(grouped_disturbance_file_is_rechecked_and_tampering_refused) {
  // docs/lmi-derivations.md, "Disturbance groups": a per-channel switched file through the
  // program; check-gains rebuilds the group map and evaluates the class LMI with the gains.
  Sandbox box;
  WriteSmallScenario(box);
  CliResult r = box.Run(
      "certify --scenario small.json --formulation switched --region uncongested --disturbance-groups per-channel "
      "--out gains.json");
  BOOST_TEST_REQUIRE(r.exit_code == 0, "certify: exit " << r.exit_code << "\n" << r.out << r.err);
  BOOST_TEST(Contains(r.out, "group gains ('per-channel')"), r.out);
  const json g = json::parse(rampart::testing::ReadText(box.dir / "gains.json"));
  BOOST_TEST(g["disturbance_groups"]["mode"] == "per-channel");
  r = box.Run("check-gains gains.json");
  BOOST_TEST(r.exit_code == 0, r.out << r.err);
  const std::vector<Tampering> tamperings = {
      {"group_gains_halved",
       [](json& g) {
         for (json& v : g["classes"][0]["beta_groups"]) v = 0.5 * v.get<double>();
       },
       3, "VIOLATED"},
      {"group_map_swapped",
       [](json& g) {
         json& m = g["disturbance_groups"]["group_of"];
         std::swap(m[0], m[1]);
       },
       3, "group map"},
      {"mode_unknown", [](json& g) { g["disturbance_groups"]["mode"] = "per-cell"; }, 2, "disturbance groups"},
      {"groups_dropped", [](json& g) { g.erase("disturbance_groups"); }, 2, "beta_groups"},
  };
  CheckTamperings(box, tamperings);
  // Groups without the switched formulation: bad input, no file.
  r = box.Run("certify --scenario small.json --formulation multiplier --region uncongested --disturbance-groups "
              "per-channel --out bad.json");
  BOOST_TEST(r.exit_code == 2, r.out << r.err);
  BOOST_TEST(!box.Exists("bad.json"));
}

BOOST_AUTO_TEST_SUITE_END()
