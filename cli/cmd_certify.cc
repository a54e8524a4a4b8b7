// `rampart certify`: certified (mu and, with --out, the gain file) or refuted with the
// reason in the layout's terms; --greedy adds sensors until certified (docs/cli.md).
#include <iostream>
#include <memory>

#include "commands.h"
#include "design_cli.h"

namespace rampart::cli {

void RegisterCertify(CLI::App& app, CommandResult& result) {
  auto options = std::make_shared<DesignCliOptions>();
  auto greedy = std::make_shared<int>(0);
  CLI::App* cmd = app.add_subcommand(
      "certify",
      "Certify a sensor layout on a region: exit 0 certified (mu, gain file with --out), 3 refuted with the "
      "infeasibility certificate and structural witnesses, 2 on bad input.");
  options->formulation = "multiplier";
  AddDesignOptions(cmd, options.get());
  cmd->add_option("--greedy", *greedy,
                  "when refuted, up to this many greedy rounds: add the sensors of every decoupled state found (or the first unmeasured state) and certify again");
  cmd->callback([options, greedy, &result]() {
    CheckDesignOutputs(*options);
    const design::DesignContext context = LoadContext(options->scenario);
    const model::Network& net = context.scenario.network;
    std::vector<int> added_states;
    const design::DesignOutcome outcome = design::RunGreedyDesign(
        context, MakeRequest(*options, context), *greedy, &added_states, [&net](int round, int state) {
          std::cerr << fmt::format("greedy {}: refuted; adding sensor {} ({})\n", round, design::StateToken(net, state),
                                   net.StateName(state));
        });
    std::vector<std::string> added;
    for (int state : added_states) added.push_back(design::StateToken(net, state));
    if (!added.empty()) {
      std::string list;
      for (size_t k = 0; k < added.size(); ++k) list += (k ? "," : "") + added[k];
      std::cout << fmt::format("greedy: added {} sensor(s): {} -> layout {}\n", added.size(), list,
                               design::FormatSensorList(outcome.layout));
    }
    result.exit_code = ReportOutcome(outcome, *options, context, std::cout);
  });
}

}  // namespace rampart::cli
