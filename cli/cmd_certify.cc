// `rampart certify`: certified (mu and, with --out, the gain file) or refuted with the
// reason in the layout's terms; --greedy adds sensors until certified; --largest-region finds
// the largest sub-region on which the layout certifies (docs/lmi-derivations.md).
#include <iostream>
#include <memory>

#include "commands.h"
#include "design_cli.h"
#include "rampart/design/largest_region.h"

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
  auto* largest_option = cmd->add_option(
      "--largest-region", options->largest_region,
      "find an inclusion-maximal sub-region of --region (same box) on which the layout certifies: forbid the branches "
      "the decoupling witnesses use, then allow each back when the region still certifies; writes the region file "
      "FILE (and --out, the certificate on it) when certified (docs/lmi-derivations.md, \"The largest certified "
      "sub-region\")");
  largest_option->excludes(cmd->get_option("--greedy"));
  cmd->callback([options, greedy, &result]() {
    CheckDesignOutputs(*options);
    const design::DesignContext context = LoadContext(options->scenario);
    if (!options->largest_region.empty()) {
      const design::DesignRequest request = MakeRequest(*options, context);
      design::LargestRegionOptions lo;
      lo.time_limit_seconds = options->time_limit;
      lo.progress = request.progress;
      const design::LargestRegionSummary s = design::FindLargestRegion(context, request, lo);
      std::cout << s.FullReport();
      if (!s.is_certified()) {
        std::cout << "no region file written (" << options->largest_region << ")\n";
        if (!s.outcome.refutation.empty()) std::cout << s.outcome.refutation;
        result.exit_code = s.status == design::LargestRegionSummary::Status::kTimeLimit ||
                                   s.outcome.summary.status == design::DesignStatus::kSolverFailed
                               ? kExitFailure
                               : kExitRefuted;
        return;
      }
      std::string description = fmt::format(
          "rampart certify --largest-region: the layout {} certifies here; forbidden branches of '{}':",
          design::FormatSensorList(s.outcome.layout), request.region.name);
      for (const design::ForbiddenBranch& f : s.forbidden)
        description += fmt::format(" {} = {};", f.node_name, f.branch_name);
      result.exit_code = ReportOutcome(s.outcome, *options, context, std::cout,
                                       {{options->largest_region, "--largest-region", design::RegionFileText(s.region, description)}});
      return;
    }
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
