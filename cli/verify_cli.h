// Opening a gain file for `rampart verify`, `lipschitz`, `compare` and `estimate`
// (docs/cli.md): one loader (design::LoadGains) and one policy, --allow-uncertified.
#pragma once

#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "rampart/design/gain_loader.h"

namespace rampart::cli {

/// The option every command that runs a gain file has.
inline void AddAllowUncertified(CLI::App* cmd, bool* flag) {
  cmd->add_flag("--allow-uncertified", *flag,
                "run a gain file the load-time recheck does not certify (a warning says why) instead of "
                "refusing it with exit 3");
}

/// design::LoadGains; its warnings go to stderr. A refused file throws
/// design::GainFileRefused (exit 3), bad input rampart::InputError (exit 2).
inline design::LoadedGains LoadGainsForRun(const std::string& path, const std::string& scenario_override,
                                           bool allow_uncertified) {
  design::GainOverrides overrides;
  overrides.scenario = scenario_override;
  overrides.allow_uncertified = allow_uncertified;
  design::LoadedGains loaded = design::LoadGains(path, overrides);
  for (const std::string& w : loaded.warnings) std::cerr << "rampart: warning: " << w << "\n";
  return loaded;
}

}  // namespace rampart::cli
