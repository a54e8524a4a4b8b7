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
    design::DesignRequest request = MakeRequest(*options);
    design::DesignOutcome outcome = design::RunDesign(context, request);
    const model::Network& net = context.scenario.network;
    std::vector<std::string> added;
    for (int step = 0; step < *greedy && !outcome.summary.is_certified(); ++step) {
      // Greedy: every decoupled state found is necessary, so add them all at once; with
      // no structural witness left, add the first unmeasured state.
      model::SensorLayout layout = outcome.layout;
      std::vector<int> states;
      for (const design::DecouplingWitness& w : outcome.witnesses) states.push_back(w.state);
      if (states.empty()) {
        const std::vector<int> unmeasured = layout.UnmeasuredStates(net);
        if (unmeasured.empty()) break;
        states.push_back(unmeasured.front());
      }
      for (int state : states) {
        design::AddSensorForState(net, state, &layout);
        added.push_back(design::StateToken(net, state));
        std::cerr << fmt::format("greedy {}: refuted; adding sensor {} ({})\n", step + 1, added.back(),
                                 net.StateName(state));
      }
      request.sensors = design::FormatSensorList(layout);
      outcome = design::RunDesign(context, request);
    }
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
