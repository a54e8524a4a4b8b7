// `rampart design`: Theorem 1 for a scenario, a sensor layout and a region; writes a
// gain file only when the independent recheck holds (docs/cli.md "design").
#include <iostream>
#include <memory>

#include "commands.h"
#include "design_cli.h"

namespace rampart::cli {

void RegisterDesign(CLI::App& app, CommandResult& result) {
  auto options = std::make_shared<DesignCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "design",
      "Design an L-infinity observer gain (Theorem 1): exit 0 with a certified gain file, 3 and no file when "
      "infeasible or refuted, 2 on bad input.");
  AddDesignOptions(cmd, options.get());
  cmd->callback([options, &result]() {
    CheckDesignOutputs(*options);
    const design::DesignContext context = LoadContext(options->scenario);
    const design::DesignOutcome outcome = design::RunDesign(context, MakeRequest(*options, context));
    result.exit_code = ReportOutcome(outcome, *options, context, std::cout);
  });
}

}  // namespace rampart::cli
