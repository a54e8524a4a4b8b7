// `rampart check-gains FILE`: recomputes the certificate of a gain file from its stored
// numbers alone (Y := P L); exit 0 holds, 3 fails, 2 bad file (docs/cli.md).
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/design/gain_file.h"

namespace rampart::cli {

void RegisterCheckGains(CLI::App& app, CommandResult& result) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "check-gains", "Recompute a gain file's certificate from the file alone: exit 0 holds, 3 fails, 2 bad file.");
  cmd->add_option("file", *path, "gain file (JSON)")->required();
  cmd->callback([path, &result]() {
    const design::GainFile g = design::ReadGainFile(*path);
    const design::Certificate c = design::RecheckCertificate(g);
    std::cout << fmt::format("{}: formulation {}, region '{}', {} states, {} sensors, alpha = {}, mu = {:.6f}\n", *path,
                             g.formulation, g.region.name, g.C.cols(), g.C.rows(), g.alpha, g.mu);
    std::cout << fmt::format("lambda_min(P) = {:.6e}; required: lambda_max <= -{:g} * lambda_min(P) = {:.6e}\n",
                             c.p_min_eigenvalue, c.margin_factor, -c.required_margin);
    for (const design::Certificate::Block& b : c.blocks)
      std::cout << fmt::format("  {}: lambda_max = {:.6e} {}\n", b.name, b.max_eigenvalue,
                               b.max_eigenvalue <= -c.required_margin ? "ok" : "VIOLATED");
    for (size_t k = 0; k < c.blocks.size() && k < g.certificate.blocks.size(); ++k) {
      const double stored = g.certificate.blocks[k].max_eigenvalue;
      const double now = c.blocks[k].max_eigenvalue;
      if (std::abs(stored - now) > 1e-6 * std::max(std::abs(stored), c.required_margin))
        std::cout << fmt::format("  note: the file states {:.6e} for {}\n", stored, c.blocks[k].name);
    }
    std::cout << (c.holds ? "certificate HOLDS\n" : "certificate FAILS: the stored gain is not certified\n");
    result.exit_code = c.holds ? kExitSuccess : kExitRefuted;
  });
}

}  // namespace rampart::cli
