// Options and output shared by `rampart design` and `rampart certify` (docs/cli.md).
#pragma once

#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "rampart/cli/exit_codes.h"
#include "rampart/design/certify.h"
#include "rampart/design/gain_file.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/sdp/sdpa_io.h"

namespace rampart::cli {

struct DesignCliOptions {
  std::string scenario;
  std::string formulation = "derived";
  std::string region = "full";
  std::string sensors;
  std::string a_source = "identity";
  std::string backend = "rampart";
  double alpha = 0.05;
  double mu1 = 1e4;
  double gamma = -1.0;
  double z_scale = 0.1;
  double margin_factor = 1e-6;
  bool search = false;
  int search_evaluations = 30;
  int search_grid = 8;
  std::string search_csv;
  std::string out;
  std::string mat;
  std::string export_sdpa;
  int witness_samples = 20000;
  int p_bandwidth = -1;
  int gain_radius = -1;
};

inline void AddDesignOptions(CLI::App* cmd, DesignCliOptions* o) {
  cmd->add_option("--scenario", o->scenario, "scenario JSON file (default: the paper's case study)");
  cmd->add_option("--formulation", o->formulation, "printed | derived | multiplier (docs/lmi-derivations.md)")
      ->check(CLI::IsMember({"printed", "derived", "multiplier"}));
  cmd->add_option("--region", o->region, "full | uncongested | region JSON file (docs/file-formats.md)");
  cmd->add_option("--sensors", o->sensors,
                  "sensor list replacing the scenario's, e.g. s2,s5,s10,on2,on4,off1 (1-based: s = section, "
                  "on = k-th on-ramp, off = k-th off-ramp)");
  cmd->add_option("--A", o->a_source, "linear part: identity | regime:uncongested | matrix file (n x n)");
  auto* alpha = cmd->add_option("--alpha", o->alpha, "decay rate alpha in (0, 1) (paper: 0.05)");
  auto* mu1 = cmd->add_option("--mu1", o->mu1, "mu1 > 0, only scales P in the output (paper: 1e4)");
  auto* search = cmd->add_flag("--search", o->search, "NLopt search over alpha and log mu0 (stderr: one line per evaluation)");
  search->excludes(alpha);
  search->excludes(mu1);
  cmd->add_option("--search-evaluations", o->search_evaluations, "NLopt evaluations after the alpha grid");
  cmd->add_option("--search-grid", o->search_grid, "alpha grid points that seed NLopt (geometric in [1e-3, 0.999])");
  cmd->add_option("--search-csv", o->search_csv, "write the search's evaluations as CSV");
  cmd->add_option("--gamma", o->gamma, "Lipschitz constant (default: the certified bound on the region)");
  cmd->add_option("--z-scale", o->z_scale, "Z = z_scale I (paper: 0.1)");
  cmd->add_option("--margin-factor", o->margin_factor,
                  "certificate margin: lambda_max(LMI) <= -margin_factor lambda_min(P)");
  cmd->add_option("--backend", o->backend, "SDP solver: rampart | csdp")->check(CLI::IsMember({"rampart", "csdp"}));
  cmd->add_option("--out", o->out, "gain file (JSON), written only when certified");
  cmd->add_option("--mat", o->mat, "the same gain file as MATLAB v5 .mat");
  cmd->add_option("--export-sdpa", o->export_sdpa, "write the SDP solved (SDPA .dat-s) for csdp, SDPA, MOSEK");
  cmd->add_option("--p-bandwidth", o->p_bandwidth,
                  "structured P: P_ab = 0 unless states a and b are at most CELLS cells apart (default dense)")
      ->check(CLI::Range(0, 1000000));
  cmd->add_option("--gain-radius", o->gain_radius,
                  "local gains: sensor k corrects only states within CELLS cells of its own (dilated LMI 1; "
                  "derived or multiplier; default dense)")
      ->check(CLI::Range(0, 1000000));
  cmd->add_option("--witness-samples", o->witness_samples, "states sampled for a state whose branch patterns exceed the exhaustive search's limit (fallback)");
}

inline design::DesignRequest MakeRequest(const DesignCliOptions& o) {
  design::DesignRequest r;
  r.sensors = o.sensors;
  r.region = o.region;
  r.problem.a.source = o.a_source;
  r.problem.gamma = o.gamma;
  r.problem.z_scale = o.z_scale;
  r.problem.p_bandwidth_cells = o.p_bandwidth;
  r.problem.gain_radius_cells = o.gain_radius;
  if (o.gain_radius >= 0 && o.formulation == "printed")
    throw InputError("--gain-radius", "", "--formulation derived or multiplier (the printed LMI has no dilated form)",
                     "printed");
  if (!design::FromString(o.formulation, &r.design.formulation))
    throw InputError("--formulation", "", "printed, derived or multiplier", o.formulation);
  r.design.alpha = o.alpha;
  r.design.mu1 = o.mu1;
  r.design.margin_factor = o.margin_factor;
  r.design.solve_margin_factor = std::max(r.design.solve_margin_factor, 10.0 * o.margin_factor);
  r.design.backend.name = o.backend;
  r.search = o.search;
  r.search_options.max_evaluations = o.search_evaluations;
  r.search_options.grid_points = o.search_grid;
  r.witness_options.samples = o.witness_samples;
  std::string error;
  if (!r.design.IsValid(&error)) throw InputError("options", "", error);
  return r;
}

inline design::DesignContext LoadContext(const std::string& path) {
  return design::MakeDesignContext(path.empty() ? model::DefaultScenario() : model::LoadScenario(path));
}

/// Prints the outcome, writes the requested files, returns the exit code.
inline int ReportOutcome(const design::DesignOutcome& r, const DesignCliOptions& o, const design::DesignContext& c,
                         std::ostream& out) {
  const model::Network& net = c.scenario.network;
  out << fmt::format("scenario: {} ({})\n", c.scenario.name, c.scenario.source);
  out << fmt::format("layout: {} sensors for {} states: {}\n", r.layout.NumSensors(), net.NumStates(),
                     design::FormatSensorList(r.layout));
  out << fmt::format("region: '{}'; formulation: {}; A: {}\n", r.region.name, o.formulation, r.info.a_source);
  if (o.formulation != "multiplier")
    out << fmt::format("gamma: {:.6g} ({}); certified upper bound {:.6g}, sampled lower bound {:.6g} ({} samples in the region)\n",
                       o.gamma >= 0 ? o.gamma : r.info.gamma_upper_bound,
                       o.gamma >= 0 ? "given" : "certified bound", r.info.gamma_upper_bound, r.info.gamma_lower_bound,
                       r.info.lower_bound_samples_in_region);
  else
    out << fmt::format("multipliers: {} free 2-branch min nodes on the region\n", r.program.variables.empty() ? 0 :
                       static_cast<int>(r.program.variables.size()) - 4);
  if (o.p_bandwidth >= 0 || o.gain_radius >= 0)
    out << fmt::format("structure: P {}; gains {}\n",
                       o.p_bandwidth >= 0 ? fmt::format("banded, {} cells", o.p_bandwidth) : std::string("dense"),
                       o.gain_radius >= 0 ? fmt::format("local, within {} cells of each sensor (dilated LMI 1)",
                                                        o.gain_radius)
                                          : std::string("dense"));
  for (const std::string& w : r.warnings) out << "warning: " << w << "\n";
  if (r.search) {
    out << r.search->Table() << r.search->BriefReport() << "\n" << r.search->nlopt_result << "\n";
    if (!o.search_csv.empty()) model::WriteFileAtomically(o.search_csv, r.search->Csv());
  }
  out << r.summary.FullReport();
  if (!o.export_sdpa.empty() && !r.program.problem.blocks.empty()) {
    sdp::WriteSdpa(r.program.problem, o.export_sdpa);
    out << "exported the SDP to " << o.export_sdpa << "\n";
  }
  if (r.summary.is_certified()) {
    out << fmt::format("CERTIFIED: mu = {:.6f}: |z[k]|^2 <= mu1 (1 - alpha)^k V[0] + mu^2 |w|_inf^2 on region '{}'\n",
                       r.gains.mu, r.region.name);
    if (!o.out.empty()) {
      design::WriteGainFile(r.gains, o.out);
      out << "wrote " << o.out << "\n";
    }
    if (!o.mat.empty()) {
      design::WriteGainMat(r.gains, o.mat);
      out << "wrote " << o.mat << "\n";
    }
    return kExitSuccess;
  }
  out << r.refutation;
  if (!o.out.empty()) out << "no gain file written (" << o.out << ")\n";
  return r.summary.status == design::DesignStatus::kSolverFailed ? kExitFailure : kExitRefuted;
}

}  // namespace rampart::cli
