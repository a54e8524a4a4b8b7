// `rampart check-gains FILE`: rebuilds what the gain file derives from its embedded
// scenario, sensor names, region and formulation, compares it with the stored numbers,
// then recomputes the certificate (Y := P L); exit 0 certified, 3 refused or failing,
// 2 bad file (README.md, docs/verification.md "What is rechecked on load").
#include <filesystem>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/gain_loader.h"
#include "rampart/design/gain_recheck.h"
#include "rampart/verify/coverage_check.h"

namespace rampart::cli {

void RegisterCheckGains(CLI::App& app, CommandResult& result) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "check-gains",
      "Rebuild A, C, Bw, Dw, Z, gamma or the multiplier structure from the gain file's embedded scenario, "
      "sensor names, region and formulation, compare them with the stored ones, then recompute the "
      "certificate: exit 0 certified, 3 refused (first mismatch named) or failing, 2 bad file.");
  cmd->add_option("file", *path, "gain file (JSON)")->required();
  cmd->callback([path, &result]() {
    const design::GainFile g = design::ReadGainFile(*path);
    const model::Scenario scenario = design::EmbeddedScenario(g, *path);
    const design::GainRecheck r = design::RecheckGains(g, scenario, std::filesystem::path(*path).parent_path());
    std::cout << fmt::format("{}: formulation {}, region '{}', {} states, {} sensors, alpha = {}, mu = {:.6f}\n", *path,
                             g.formulation, g.region.name, g.C.cols(), g.C.rows(), g.alpha, g.mu);
    for (const std::string& d : r.derived) std::cout << "  derived: " << d << "\n";
    for (const std::string& n : r.notes) std::cout << "  note: " << n << "\n";
    if (r.mismatch) {
      std::cout << "  MISMATCH: " << r.mismatch->Describe() << "\n";
      std::cout << "certificate REFUSED: the stored numbers are not those of the file's own scenario, sensors, "
                   "region and formulation\n";
      result.exit_code = kExitRefuted;
      return;
    }
    const design::Certificate& c = r.certificate;
    std::cout << fmt::format("lambda_min(P) = {:.6e}; required: lambda_max <= -{:g} * lambda_min(P) = {:.6e}\n",
                             c.p_min_eigenvalue, c.margin_factor, -c.required_margin);
    for (const design::Certificate::Block& b : c.blocks)
      std::cout << fmt::format("  {}: lambda_max = {:.6e} {}\n", b.name, b.max_eigenvalue,
                               b.max_eigenvalue <= -c.required_margin ? "ok" : "VIOLATED");
    if (!c.holds) {
      std::cout << "certificate FAILS: the stored gain is not certified\n";
    } else if (!r.stored_certificate_matches) {
      std::cout << "  the stored certificate differs: " << r.stored_certificate_difference << "\n";
      std::cout << "certificate REFUSED: the file's certificate is not the one its numbers give\n";
    } else if (!r.assumptions.empty()) {
      for (const std::string& a : r.assumptions) std::cout << "  assumption: " << a << "\n";
      std::cout << "certificate HOLDS only under the assumption above: NOT CERTIFIED\n";
    } else {
      std::cout << "certificate HOLDS\n";
    }
    // The componentwise bound (theorem C) holds for every gain; what this one makes of it in
    // free flow is a number of the file alone (information: no part of the verdict).
    const verify::FreeFlowComponentwise cw = verify::ComponentwiseInFreeFlow(scenario, g);
    std::cout << fmt::format(
        "  componentwise bound (docs/lmi-derivations.md, \"Componentwise bound\"): in free flow G = |I + J - L C| has "
        "spectral radius {:.4f} and largest row sum {:.4f}: {}\n",
        cw.spectral_radius, cw.row_sum_max,
        cw.spectral_radius < 1.0 ? "the bound contracts there (verify --protocol --componentwise --observer plain)"
                                 : "the one-step bound does not contract there (a gain with local support does better)");
    result.exit_code = r.is_certified() ? kExitSuccess : kExitRefuted;
  });
}

}  // namespace rampart::cli
