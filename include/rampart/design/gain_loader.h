// One way to open a gain file for a run (verify, lipschitz, compare, estimate, check-gains):
// read it, parse its embedded scenario (relative paths against the gain file's folder),
// recheck it against that scenario (gain_recheck.h), and check that it fits the scenario
// the run uses. docs/file-formats.md, "gain file"; docs/verification.md.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rampart/design/context.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/gain_recheck.h"
#include "rampart/model/actm.h"

namespace rampart::design {

/// What a run may put in place of the gain file's own data.
struct GainOverrides {
  /// A scenario file run instead of the embedded one (same states and sensors); the
  /// recheck is still against the embedded scenario, which the certificate is about.
  std::string scenario;
  /// Run a file the recheck does not certify (a warning says why) instead of refusing it.
  bool allow_uncertified = false;
};

/// A gain file the recheck does not certify, refused for a run (the CLI's exit 3).
class GainFileRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A gain file ready to run.
struct LoadedGains {
  std::string path;
  GainFile gains;
  /// The scenario the run uses (context.scenario: the override, or the embedded one with
  /// the gain file's sensor layout), its nominal inputs (context.inputs) and profile.
  DesignContext context;
  std::optional<model::ActmModel> model;  ///< the ACTM of context.scenario (A = I); always set
  GainRecheck recheck;                    ///< against the embedded scenario
  std::vector<std::string> warnings;      ///< why an allowed uncertified file is not certified
  const model::Scenario& scenario() const { return context.scenario; }
  const model::StepInputs& nominal_inputs() const { return context.inputs; }
};

/// EmbeddedScenario and CheckFits are the gain-file format's (model/gain_file.h).
using model::CheckFits;
using model::EmbeddedScenario;

/// Reads, rechecks and fits a gain file. Throws GainFileRefused naming the file and the
/// recheck's verdict when it is not certified and `overrides.allow_uncertified` is false,
/// and rampart::InputError for a file that cannot be read or does not fit.
LoadedGains LoadGains(const std::string& path, const GainOverrides& overrides = {});

}  // namespace rampart::design
