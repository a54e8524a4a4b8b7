// Each subcommand registers itself on the CLI11 app and sets the exit code
// through the shared `result` when it runs. One file per subcommand: cmd_<name>.cc.
#pragma once

#include <CLI/CLI.hpp>

namespace rampart::cli {

/// Filled by the subcommand that ran.
struct CommandResult {
  int exit_code = 0;
};

void RegisterSimulate(CLI::App& app, CommandResult& result);
void RegisterDemo(CLI::App& app, CommandResult& result);
void RegisterSdp(CLI::App& app, CommandResult& result);
void RegisterCalibrate(CLI::App& app, CommandResult& result);
void RegisterSumo(CLI::App& app, CommandResult& result);
void RegisterImport(CLI::App& app, CommandResult& result);
void RegisterEstimate(CLI::App& app, CommandResult& result);
void RegisterScenario(CLI::App& app, CommandResult& result);

void RegisterDesign(CLI::App& app, CommandResult& result);
void RegisterCertify(CLI::App& app, CommandResult& result);
void RegisterCheckGains(CLI::App& app, CommandResult& result);
void RegisterLipschitz(CLI::App& app, CommandResult& result);
void RegisterVerify(CLI::App& app, CommandResult& result);
void RegisterCompare(CLI::App& app, CommandResult& result);
void RegisterSweep(CLI::App& app, CommandResult& result);
void RegisterLayout(CLI::App& app, CommandResult& result);
void RegisterTuneObserver(CLI::App& app, CommandResult& result);

}  // namespace rampart::cli
