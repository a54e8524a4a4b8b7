// rampart: design and certify robust observers for freeway traffic density.
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/design/gain_loader.h"

namespace {

using rampart::cli::CommandResult;

struct Subcommand {
  std::string_view name;
  void (*add)(CLI::App& app, CommandResult& result);
};

// One line per subcommand (cli/commands.h), in the order of `rampart --help`.
constexpr Subcommand kSubcommands[] = {
    {"simulate", rampart::cli::RegisterSimulate},
    {"scenario", rampart::cli::RegisterScenario},
    {"demo", rampart::cli::RegisterDemo},
    {"sdp", rampart::cli::RegisterSdp},
    {"calibrate", rampart::cli::RegisterCalibrate},
    {"sumo", rampart::cli::RegisterSumo},
    {"import", rampart::cli::RegisterImport},
    {"estimate", rampart::cli::RegisterEstimate},
    {"design", rampart::cli::RegisterDesign},
    {"certify", rampart::cli::RegisterCertify},
    {"check-gains", rampart::cli::RegisterCheckGains},
    {"lipschitz", rampart::cli::RegisterLipschitz},
    {"verify", rampart::cli::RegisterVerify},
    {"compare", rampart::cli::RegisterCompare},
    {"sweep", rampart::cli::RegisterSweep},
    {"layout", rampart::cli::RegisterLayout},
    {"tune-observer", rampart::cli::RegisterTuneObserver},
};

// Registers only the subcommand that `first_argument` names, or all of them when it
// names none (`--help`, a misspelt name: CLI11 then lists or suggests them all).
// Registering every option of every subcommand was a third of the start-up time of a
// small `rampart sdp` (docs/decisions.md, "Start-up: one subcommand registered").
// The full registration checks that each entry's name is the one its function
// registers, so a wrong name cannot go unnoticed: `rampart --help` fails (exit 1).
void AddSubcommands(CLI::App& app, CommandResult& result, std::string_view first_argument) {
  for (const Subcommand& subcommand : kSubcommands) {
    if (subcommand.name == first_argument) {
      subcommand.add(app, result);
      return;
    }
  }
  const auto all = [](CLI::App*) { return true; };
  for (const Subcommand& subcommand : kSubcommands) {
    subcommand.add(app, result);
    const std::vector<CLI::App*> added = app.get_subcommands(all);
    if (added.empty() || added.back()->get_name() != subcommand.name) {
      throw std::logic_error("the subcommand table of cli/main.cc names '" +
                             std::string(subcommand.name) +
                             "' for a function that registers another name");
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace rampart::cli;
  CLI::App app{
      "rampart: design and certify robust L-infinity observers for freeway traffic density\n"
      "(ACTM with on- and off-ramps). Exit codes: 0 success, 1 failure, 2 bad input,\n"
      "3 refuted or infeasible, 4 verification found a violation."};
  app.require_subcommand(1);
  CommandResult result;
  try {
    AddSubcommands(app, result, argc > 1 ? argv[1] : "");
  } catch (const std::exception& e) {
    std::cerr << "rampart: failure: " << e.what() << "\n";
    return kExitFailure;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  } catch (const rampart::design::GainFileRefused& e) {
    std::cerr << "rampart: refused: " << e.what() << "\n";
    return kExitRefuted;
  } catch (const std::invalid_argument& e) {
    std::cerr << "rampart: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "rampart: failure: " << e.what() << "\n";
    return kExitFailure;
  }
  return result.exit_code;
}
