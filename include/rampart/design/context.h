// From a scenario and the CLI's words (sensor list, region, A) to the design's data
// (docs/cli.md "design", docs/file-formats.md "sensor list", "region file").
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"
#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"
#include "rampart/model/sensors.h"

namespace rampart::design {

/// Parses a sensor list: comma-separated tokens s<i> (section i), on<k> (the k-th
/// on-ramp), off<k> (the k-th off-ramp), all 1-based, e.g. "s2,s5,s10,on2,on4,off1".
/// Spaces are ignored. Throws rampart::InputError (source "--sensors") naming the token.
model::SensorLayout ParseSensorList(const std::string& list, const model::Network& network);
/// The same syntax, sections first (round trip of ParseSensorList).
std::string FormatSensorList(const model::SensorLayout& layout);
/// The list token of state j: "s3", "on2", "off1".
std::string StateToken(const model::Network& network, int j);
/// Adds the sensor measuring state j to the layout (no-op if present).
void AddSensorForState(const model::Network& network, int j, model::SensorLayout* layout);

/// The design's view of a scenario: nominal step inputs (beta = split ratio, xi, u of
/// step 1) and, to make region tightening valid for every step, the input profile.
struct DesignContext {
  model::Scenario scenario;
  model::StepInputs inputs;
  model::InputProfile profile;
  /// Every distinct (beta, xi) of the profile other than the nominal one, with step 1's u:
  /// the envelope the certified gamma covers (ProblemOptions::envelope).
  std::vector<model::StepInputs> envelope;
  std::vector<std::string> warnings;
};
/// Throws rampart::InputError.
DesignContext MakeDesignContext(model::Scenario scenario);

/// The envelope of the regimes the scenario's traffic visits (docs/lmi-derivations.md,
/// "switched"): the full box [0, rho_m]^n with, per min node, the branches active at some
/// state of `runs` simulated runs (the scenario's own profile, then runs - 1 generator
/// profiles reseeded like `rampart verify`'s, each with a random process disturbance of
/// norm up to `disturbance` and the state kept in the box), and at `probes` random states
/// within `radius` (max-norm) of each (an estimate near the truth). Deterministic.
model::Region EnvelopeRegion(const model::ActmModel& model, const DesignContext& context, int runs,
                             double disturbance, double radius, int probes);

/// The region `spec` ("full", "uncongested", "envelope", "envelope:RUNS" or a region file)
/// with every branch that cannot be active on its box at any step of the profile removed
/// (interval bounds).
model::Region MakeRegionForProfile(const std::string& spec, const model::ActmModel& model,
                                   const DesignContext& context);
/// ORs into `table` (node x branch) every branch that can be active on `region` at some
/// step of the context's input profile (interval bounds; steps where the region is empty
/// add nothing).
void AddBranchesActiveOverProfile(const model::Region& region, const model::ActmModel& model,
                                  const DesignContext& context, std::vector<std::vector<bool>>* table);

}  // namespace rampart::design
