// Time-varying inputs: boundary flows, ramp demands, split ratios and on-ramp
// parameters over a horizon, from a seeded generator or a CSV file
// (docs/file-formats.md, "Input profiles").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "rampart/model/actm.h"

namespace rampart::model {

/// Inputs of K steps. Column k is step k (time k T).
struct InputProfile {
  Eigen::MatrixXd u;     ///< m x K: f_in, f_out, fhat_j, fcheck_l [veh/s]
  Eigen::MatrixXd beta;  ///< NO x K split ratios in [0, 1]
  Eigen::MatrixXd xi;    ///< NI x K on-ramp parameters in [0, w_c] [m/s]

  int NumSteps() const { return static_cast<int>(u.cols()); }
  /// Copies step k into `out` (resized when needed; no allocation once sized).
  void Get(int k, StepInputs* out) const;
  StepInputs At(int k) const;
  /// Throws rampart::InputError naming `source` and the column/step of the first
  /// bad value (sizes, NaN, negative flow, beta outside [0, 1], xi outside [0, w_c]).
  void Validate(const Network& network, const std::string& source) const;
};

/// A period in which the exit of the stretch drops to `capacity` (an incident or a
/// downstream bottleneck): f_out = capacity for start <= t < end.
struct BottleneckEpisode {
  double start_seconds = 0.0;
  double end_seconds = 0.0;
  double capacity_veh_per_s = 0.0;
};

/// A period in which every demand (f_in and every fhat) is multiplied by `factor`.
struct DemandEpisode {
  double start_seconds = 0.0;
  double end_seconds = 0.0;
  double factor = 1.0;
};

/// The seeded generator. Each demand is mean * (1 + relative_variation z[k]), with z
/// an AR(1) process of unit variance and correlation time `correlation_time_seconds`
/// (z[k+1] = a z[k] + sqrt(1 - a^2) n[k], a = exp(-T / tau), n standard normal),
/// independent for each input, then clipped to [0, capacity]. Episodes set f_out or
/// scale the demands. The same seed gives the same profile (random.h).
struct ProfileGeneratorSpec {
  double mainline_demand_veh_per_s = 0.45;        ///< mean f_in
  double on_ramp_demand_veh_per_s = 0.06;         ///< mean fhat_j
  double off_ramp_exit_capacity_veh_per_s = 0.5;  ///< mean fcheck_l
  /// f_out outside bottleneck episodes; negative means the capacity of section N.
  double downstream_capacity_veh_per_s = -1.0;
  double relative_variation = 0.15;
  double correlation_time_seconds = 60.0;
  std::vector<BottleneckEpisode> bottlenecks;
  std::vector<DemandEpisode> demand_peaks;

  /// False with a message naming the field when a value is impossible.
  bool IsValid(std::string* error) const;
};

/// Generates `steps` steps with constant beta (size NO) and xi (size NI).
InputProfile GenerateInputProfile(const Network& network, const ProfileGeneratorSpec& spec,
                                  const Eigen::VectorXd& beta, const Eigen::VectorXd& xi, int steps,
                                  std::uint64_t seed);

/// Column names of a profile CSV (1-based): step, time_s, f_in, f_out, fhat_1..,
/// fcheck_1.., beta_1.., xi_1..
std::vector<std::string> InputProfileColumns(const Network& network);
/// The profile as CSV with a header row (the format ReadInputProfileCsv reads).
std::string InputProfileToCsv(const Network& network, const InputProfile& profile);
/// Reads the first `steps` rows of a profile CSV. Required columns: f_in, f_out,
/// fhat_j, fcheck_l; optional beta_l and xi_j (missing ones take `beta` / `xi`);
/// optional step and time_s (ignored). Throws rampart::InputError naming the file,
/// the row and the column.
InputProfile ReadInputProfileCsv(const std::string& path, const Network& network, int steps,
                                 const Eigen::VectorXd& beta, const Eigen::VectorXd& xi);
/// The same for CSV text held in memory (a gain file's embedded scenario, "inputs":
/// {"csv_text": ...}); `source` names it in messages.
InputProfile ParseInputProfileCsv(const std::string& text, const std::string& source, const Network& network,
                                  int steps, const Eigen::VectorXd& beta, const Eigen::VectorXd& xi);

}  // namespace rampart::model
