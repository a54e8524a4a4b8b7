// Scenario files: the network, ramps, sensors, noise, input profiles, steps and the
// initial state of one simulation (docs/file-formats.md, "Scenario file").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "rampart/model/actm.h"
#include "rampart/model/profiles.h"
#include "rampart/model/protocol.h"
#include "rampart/model/sensors.h"

namespace rampart::model {

enum class InputSource {
  kGenerator,  ///< the seeded generator (ProfileGeneratorSpec)
  kCsv,        ///< a CSV file (ReadInputProfileCsv)
};
std::string ToString(InputSource source);

struct Scenario {
  std::string name;
  std::string description;
  std::string source;  ///< the file it was read from, or "<embedded default scenario>"
  Network network;
  SensorLayout sensors;
  /// r [(veh/m)^2]: w ~ N(0, r I). The file gives sensors.noise_variance or
  /// sensors.noise_std_veh_per_m (then r = std^2).
  double noise_variance = 1e-3;
  int steps = 3000;               ///< K = k_f
  std::uint64_t seed = 1;         ///< seeds the generator (stream 1) and the noise (stream 2)
  Eigen::VectorXd initial_state;  ///< x[0], size n [veh/m]
  Eigen::VectorXd split_ratio;    ///< beta per off-ramp (size NO), unless the CSV gives beta_l
  Eigen::VectorXd xi;             ///< xi per on-ramp (size NI) [m/s], unless the CSV gives xi_j
  InputSource input_source = InputSource::kGenerator;
  ProfileGeneratorSpec generator;
  std::filesystem::path input_csv;  ///< resolved path (relative to the scenario file)
  /// The profile CSV's text: the file's, read once when parsed, or the scenario's own
  /// ("inputs": {"csv_text": ...}, as a gain file embeds it; `input_csv` is then empty).
  std::string input_csv_text;
  /// What estimators know and what disturbs the truth (protocol.h); `present` false
  /// without an "estimation" section (the paper's setting).
  EstimationProtocol estimation;
  /// Accepted but noteworthy facts, e.g. the fundamental diagram's discontinuity.
  std::vector<std::string> warnings;
  /// The JSON text it was parsed from (verbatim), for provenance in outputs.
  std::string json_text;

  /// The inputs of `steps` steps: the generator seeded with DeriveSeed(seed, 1), or the
  /// first `steps` rows of the CSV. Throws rampart::InputError.
  InputProfile BuildInputProfile() const;
  /// The measurement model, noise seeded with DeriveSeed(seed, 2).
  MeasurementModel BuildMeasurementModel() const;
};

/// `json_text` with a CSV input file replaced by its text ("inputs": {"csv_text": ...}), so
/// the scenario can be parsed again without the file (a gain file's embedded scenario:
/// check-gains and every reader of the gain file rebuild the design from it alone), the
/// bytes the scenario read when parsed. Other scenarios: `json_text` as it is.
std::string SelfContainedJson(const Scenario& scenario);

/// xi default when a scenario gives none: w_c / 2 (docs/model.md, "xi").
double DefaultXi(const Network& network);

/// Parses scenario JSON. `source_name` names the text in messages; relative CSV paths
/// are resolved against `base_dir`. Throws rampart::InputError naming the source and
/// the field (missing field, wrong type, wrong length, unknown sensor index, NaN,
/// negative length, CFL violated, unknown field, ...).
Scenario ParseScenario(const std::string& json_text, const std::string& source_name,
                       const std::filesystem::path& base_dir = {});
/// Reads and parses a scenario file.
Scenario LoadScenario(const std::string& path);

/// The paper's case study (examples/paper_case_study/scenario.json, embedded at build time).
Scenario DefaultScenario();
std::string DefaultScenarioJson();

}  // namespace rampart::model
