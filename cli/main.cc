// rampart: design and certify robust observers for freeway traffic density.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/design/gain_loader.h"

int main(int argc, char** argv) {
  using namespace rampart::cli;
  CLI::App app{
      "rampart: design and certify robust L-infinity observers for freeway traffic density\n"
      "(ACTM with on- and off-ramps). Exit codes: 0 success, 1 failure, 2 bad input,\n"
      "3 refuted or infeasible, 4 verification found a violation."};
  app.require_subcommand(1);
  CommandResult result;
  // One line per subcommand (cli/commands.h).
  RegisterSimulate(app, result);
  RegisterScenario(app, result);
  RegisterDemo(app, result);
  RegisterSdp(app, result);
  RegisterCalibrate(app, result);
  RegisterSumo(app, result);
  RegisterImport(app, result);
  RegisterEstimate(app, result);
  RegisterDesign(app, result);
  RegisterCertify(app, result);
  RegisterCheckGains(app, result);
  RegisterLipschitz(app, result);
  RegisterVerify(app, result);
  RegisterCompare(app, result);
  RegisterSweep(app, result);
  RegisterLayout(app, result);
  RegisterTuneObserver(app, result);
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
