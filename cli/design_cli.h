// Options and output shared by `rampart design` and `rampart certify` (docs/cli.md).
#pragma once

#include <algorithm>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "rampart/cli/exit_codes.h"
#include "rampart/design/certify.h"
#include "rampart/design/gain_file.h"
#include "rampart/io/file.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/multirate.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/scenario.h"
#include "rampart/model/weights_horizon.h"
#include "rampart/sdp/sdpa_io.h"
#include "rampart/verify/replay.h"
#include "sensor_periods.h"
#include "training_runs.h"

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
  std::string export_sdpa_equilibrated;  ///< the equilibrated SDP, the one the solver is given
  int solver_max_iterations = 0;         ///< > 0: the SDP solver's iteration limit
  int witness_samples = 20000;
  int p_bandwidth = -1;
  int gain_radius = -1;
  std::vector<std::string> classes;      ///< switched: further regime classes
  std::vector<double> class_alphas;      ///< switched: their rates (default 0)
  double growth_weight = 1e3;            ///< switched: objective weight of the growth slacks
  double time_limit = 0.0;               ///< seconds, 0: none
  bool fixed_rates = false;              ///< switched: no growth slack
  int refinements = 1;                   ///< switched: refinement passes
  std::string weights_from;              ///< "protocol" or a training directory (noise_weights.h)
  int weights_horizon = 0;               ///< model-error horizon H [steps]; 0: the longest sensor period
  double weights_floor = 1e-2;           ///< weight floor, relative to the largest
  std::vector<double> weights_periods;   ///< training directory: sensor periods [s] (causal aggregation)
  bool two_stage = false;                ///< switched: class 1's gain, then each class's rate
  std::string disturbance_groups = "single";  ///< switched: single | readings-process | per-channel
  std::string disturbance_scale = "protocol"; ///< grouped: the objective's channel scales
  std::string largest_region;                 ///< certify --largest-region: the region file written
};

/// --p-bandwidth and --gain-radius (structured designs; -1, dense, when not given), for
/// design, certify and layout.
inline void AddStructureOptions(CLI::App* cmd, int* p_bandwidth, int* gain_radius) {
  cmd->add_option("--p-bandwidth", *p_bandwidth,
                  "structured P: P_ab = 0 unless states a and b are at most CELLS cells apart (default dense)")
      ->check(CLI::Range(0, 1000000));
  cmd->add_option("--gain-radius", *gain_radius,
                  "local gains: sensor k corrects only states within CELLS cells of its own (dilated LMI 1; "
                  "derived or multiplier; default dense)")
      ->check(CLI::Range(0, 1000000));
}

/// --solver-max-iterations (design, certify, layout): the SDP solver's iteration limit.
inline void AddSolverIterationsOption(CLI::App* cmd, int* max_iterations) {
  cmd->add_option("--solver-max-iterations", *max_iterations,
                  "the SDP solver's iteration limit (default 100); a solve it ends reaches no verdict (MaxIterations)")
      ->check(CLI::Range(1, 100000));
}

/// --gain-radius needs the dilated LMI 1, which the printed formulation does not have.
inline void CheckGainRadiusFormulation(int gain_radius, const std::string& formulation) {
  if (gain_radius >= 0 && (formulation == "printed" || formulation == "switched"))
    throw InputError("--gain-radius", "",
                     "--formulation derived or multiplier (the printed and switched LMIs have no dilated form)",
                     formulation);
}

inline void AddDesignOptions(CLI::App* cmd, DesignCliOptions* o) {
  cmd->add_option("--scenario", o->scenario, "scenario JSON file (default: the paper's case study)");
  cmd->add_option("--formulation", o->formulation,
                  "printed | derived | multiplier | switched (one P and L, a rate per regime class; "
                  "docs/lmi-derivations.md)")
      ->check(CLI::IsMember({"printed", "derived", "multiplier", "switched"}));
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
  cmd->add_option("--export-sdpa-equilibrated", o->export_sdpa_equilibrated,
                  "write the same SDP after the equilibration the solver is given (SDPA .dat-s; docs/lmi-derivations.md, "
                  "\"Conditioning\"): the problem the backend actually solves");
  AddSolverIterationsOption(cmd, &o->solver_max_iterations);
  AddStructureOptions(cmd, &o->p_bandwidth, &o->gain_radius);
  cmd->add_option("--class", o->classes,
                  "switched: a further regime class (full | uncongested | region file), repeatable; class 1 is "
                  "--region at --alpha");
  cmd->add_option("--class-alpha", o->class_alphas,
                  "switched: the rate asked for each --class (default 0); a growth slack is added and the "
                  "certified rate written to the gain file");
  cmd->add_option("--growth-weight", o->growth_weight,
                  "switched: objective weight of the growth slacks against the disturbance gains")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--fixed-rates", o->fixed_rates,
                "switched: every class at exactly its --class-alpha, no growth slack (infeasible: a checked ray)");
  cmd->add_option("--refinements", o->refinements,
                  "switched: solves after the first with the growth slack shaped by the previous P (each no worse)")
      ->check(CLI::Range(0, 10));
  cmd->add_flag("--two-stage", o->two_stage,
                "switched: design class 1 alone (the multiplier design; with --disturbance-groups the grouped "
                "design of class 1), then the best rate of every class for that P and L (one small SDP per class; "
                "the observer is class 1's)");
  cmd->add_option("--disturbance-groups", o->disturbance_groups,
                  "switched: one disturbance gain per group of w in every class (docs/lmi-derivations.md, "
                  "\"Disturbance groups\"): single (one ball, the default) | readings-process | per-channel")
      ->check(CLI::IsMember({"single", "readings-process", "per-channel"}));
  cmd->add_option("--disturbance-scale", o->disturbance_scale,
                  "grouped: weigh each group's gain in the objective by its mean square on the scenario's training "
                  "run (protocol, default) or equally (equal)")
      ->check(CLI::IsMember({"protocol", "equal"}));
  cmd->add_option("--time-limit", o->time_limit,
                  "wall-clock limit in seconds for the solve and the witness search (0: none); states the "
                  "search did not decide are named")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--weights-from", o->weights_from,
                  "weight Bw and Dw by a training run's model and reading errors (docs/lmi-derivations.md, "
                  "\"Weights from data\"): protocol (the scenario's simulated training run, its training seed) or a "
                  "directory with states.csv (truth), inputs.csv (the estimators' inputs) and measurements.csv");
  cmd->add_option("--weights-horizon", o->weights_horizon,
                  "model error = RMS error of the H-step model prediction from the true state (default 0: H = "
                  "the longest sensor period of the training readings, the longest run of the model between "
                  "corrections)")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--weights-floor", o->weights_floor,
                  "weights below FLOOR times the largest are raised to it (default 0.01)")
      ->check(CLI::Range(1e-9, 1.0));
  cmd->add_option("--weights-periods", o->weights_periods,
                  "training directory: sensor periods [s] (one for all or one per sensor); the per-step readings "
                  "are averaged over each period and used from the step after it (default: every step)")
      ->delimiter(',');
  cmd->add_option("--witness-samples", o->witness_samples, "states sampled for a state whose branch patterns exceed the exhaustive search's limit (fallback)");
}

/// The noise weights of --weights-from: the scenario's protocol training run, or a training
/// directory read with the measurement readers of `rampart estimate` (same range check,
/// same causal aggregation).
inline design::NoiseWeights LoadNoiseWeights(const DesignCliOptions& o, const design::DesignContext& c) {
  design::NoiseWeightOptions wo;
  wo.horizon_steps = o.weights_horizon;
  wo.floor_relative = o.weights_floor;
  if (!o.sensors.empty())
    throw InputError("--weights-from", "", "the scenario's own sensors (no --sensors: the training readings are theirs)",
                     "--sensors " + o.sensors);
  const model::Scenario& s = c.scenario;
  if (o.weights_from == "protocol") {
    if (!o.weights_periods.empty())
      throw InputError("--weights-periods", "", "only with a training directory (the protocol has its own periods)",
                       "--weights-from protocol");
    if (wo.horizon_steps == 0 && s.estimation.present) wo.horizon_steps = model::ProtocolWeightsHorizon(s);
    return design::NoiseWeightsFromProtocol(s, wo);
  }
  const TrainingDirectory t = ReadTrainingDirectory(o.weights_from, s, o.weights_periods, "--weights-periods", "--weights-from");
  if (wo.horizon_steps == 0)
    wo.horizon_steps = *std::max_element(t.schedule.period_steps.begin(), t.schedule.period_steps.end());
  design::NoiseWeights w = design::EstimateNoiseWeights(model::ActmModel(s.network), t.inputs, t.truth, t.m.y,
                                                        s.sensors.StateIndices(s.network), wo, o.weights_from);
  w.source = "directory";
  w.directory = o.weights_from;
  w.sensor_periods_steps = t.schedule.period_steps;
  return w;
}

/// The request from the options: the only place a design reads the region and A files.
inline design::DesignRequest MakeRequest(const DesignCliOptions& o, const design::DesignContext& c) {
  design::DesignRequest r;
  r.problem.a.source = o.a_source;
  r.problem.gamma = o.gamma;
  r.problem.z_scale = o.z_scale;
  r.problem.p_bandwidth_cells = o.p_bandwidth;
  r.problem.gain_radius_cells = o.gain_radius;
  CheckGainRadiusFormulation(o.gain_radius, o.formulation);
  r.switched = o.formulation == "switched";
  if (r.switched) {
    r.design.formulation = design::Formulation::kMultiplier;
    r.class_alphas = o.class_alphas;
    r.switched_options.growth_weight = o.growth_weight;
    r.switched_options.fixed_rates = o.fixed_rates;
    r.switched_options.refinements = o.refinements;
    r.switched_options.two_stage = o.two_stage;
    r.switched_options.disturbance_groups = o.disturbance_groups;
    r.disturbance_scale = o.disturbance_scale;
  } else if (o.disturbance_groups != "single") {
    throw InputError("--disturbance-groups", "", "only with --formulation switched", o.disturbance_groups);
  } else if (!design::FromString(o.formulation, &r.design.formulation)) {
    throw InputError("--formulation", "", "printed, derived, multiplier or switched", o.formulation);
  } else if (!o.classes.empty()) {
    throw InputError("--class", "", "only with --formulation switched", o.classes.front());
  }
  r.design.alpha = o.alpha;
  r.design.mu1 = o.mu1;
  r.design.margin_factor = o.margin_factor;
  r.design.solve_margin_factor = std::max(r.design.solve_margin_factor, 10.0 * o.margin_factor);
  r.design.backend.name = o.backend;
  if (o.solver_max_iterations > 0) r.design.backend.solver.max_iterations = o.solver_max_iterations;
  r.search = o.search;
  r.search_options.max_evaluations = o.search_evaluations;
  r.search_options.grid_points = o.search_grid;
  r.witness_options.samples = o.witness_samples;
  r.time_limit_seconds = o.time_limit;
  r.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  std::string error;
  if (!r.design.IsValid(&error)) throw InputError("options", "", error);
  const model::Network& net = c.scenario.network;
  if (!o.sensors.empty()) r.sensors = design::ParseSensorList(o.sensors, net);
  r.region = design::MakeRegionForProfile(o.region, model::ActmModel(net), c);
  for (const std::string& spec : o.classes)
    r.classes.push_back({spec, design::MakeRegionForProfile(spec, model::ActmModel(net), c)});
  if (o.a_source != "identity" && o.a_source.rfind("regime:", 0) != 0)
    r.problem.a.matrix = design::ReadMatrixFile(o.a_source, net.NumStates());
  if (!o.weights_from.empty()) {
    r.problem.weights = LoadNoiseWeights(o, c);
    std::cerr << r.problem.weights.Report(net);
  }
  return r;
}

inline design::DesignContext LoadContext(const std::string& path) {
  return design::MakeDesignContext(path.empty() ? model::DefaultScenario() : model::LoadScenario(path));
}

/// Checks every output path before the design starts (docs/file-formats.md "Limits and
/// output paths"): a bad path is refused before a minute of solving, not after.
inline void CheckDesignOutputs(const DesignCliOptions& o) {
  std::vector<std::filesystem::path> paths;
  std::vector<std::string> options;
  const std::pair<const std::string*, const char*> outputs[] = {
      {&o.out, "--out"},
      {&o.mat, "--mat"},
      {&o.search_csv, "--search-csv"},
      {&o.export_sdpa, "--export-sdpa"},
      {&o.export_sdpa_equilibrated, "--export-sdpa-equilibrated"},
      {&o.largest_region, "--largest-region"}};
  for (const auto& [path, option] : outputs) {
    if (path->empty()) continue;
    paths.push_back(io::CheckOutputFile(*path, option));
    options.push_back(option);
  }
  io::CheckDistinctOutputs(paths, options);
}

/// Prints the outcome, writes the requested files (one transaction: all or none),
/// returns the exit code.
/// `also` (path, option, contents) are further files written with the gain file, only when
/// certified.
struct ExtraOutput {
  std::string path, option, contents;
};
inline int ReportOutcome(const design::DesignOutcome& r, const DesignCliOptions& o, const design::DesignContext& c,
                         std::ostream& out, const std::vector<ExtraOutput>& also = {}) {
  const model::Network& net = c.scenario.network;
  out << fmt::format("scenario: {} ({})\n", c.scenario.name, c.scenario.source);
  out << fmt::format("layout: {} sensors for {} states: {}\n", r.layout.NumSensors(), net.NumStates(),
                     design::FormatSensorList(r.layout));
  out << fmt::format("region: '{}'; formulation: {}; A: {}\n", r.region.name, o.formulation, r.info.a_source);
  if (o.formulation != "multiplier" && o.formulation != "switched")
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
  io::OutputTransaction outputs;
  if (r.search) {
    out << r.search->Table() << r.search->BriefReport() << "\n" << r.search->nlopt_result << "\n";
    if (!o.search_csv.empty()) outputs.StageFile(o.search_csv, "--search-csv", r.search->Csv());
  }
  out << r.summary.FullReport();
  if (!o.export_sdpa.empty() && !r.program.problem.blocks.empty()) {
    sdp::WriteSdpa(r.program.problem, outputs.StageFile(o.export_sdpa, "--export-sdpa").string());
    out << "exported the SDP to " << o.export_sdpa << "\n";
  }
  if (!o.export_sdpa_equilibrated.empty() && !r.program.problem.blocks.empty()) {
    const sdp::Problem& p = r.program.problem;
    sdp::WriteSdpa(design::ComputeEquilibration(p).Apply(p),
                   outputs.StageFile(o.export_sdpa_equilibrated, "--export-sdpa-equilibrated").string());
    out << "exported the equilibrated SDP to " << o.export_sdpa_equilibrated << "\n";
  }
  if (r.summary.is_certified() && r.gains.formulation == "switched") {
    out << "CERTIFIED (switched): V[k+1] <= (1 - alpha_c) V[k] + beta_c |w[k]|^2 whenever x[k] and xhat[k] are both "
           "in class c; |z[k]|^2 <= mu1 V[k]\n";
    for (size_t c = 0; c < r.gains.classes.size(); ++c) {
      const design::RegimeClass& k = r.gains.classes[c];
      out << fmt::format("  class {} '{}': alpha = {:.6g} ({}), beta = {:.6g}, {} free min nodes\n", c + 1,
                         k.region.name, k.alpha, k.alpha > 0 ? "decay" : "growth factor " + fmt::format("{:.6g}", 1.0 - k.alpha),
                         k.beta, k.multipliers.size());
      if (k.beta_groups.size() > 0 && r.gains.disturbance_scale.size() == k.beta_groups.size()) {
        // sum_g beta_g wbar_g^2: the class's disturbance term at the training run's scales.
        const double term = k.beta_groups.dot(r.gains.disturbance_scale.cwiseAbs2());
        out << fmt::format(
            "    {} group gains ('{}'), in [{:.4g}, {:.4g}]; at the training scales sum_g beta_g wbar_g^2 = {:.4g} "
            "(one ball: beta |wbar|^2 = {:.4g})\n",
            k.beta_groups.size(), r.gains.disturbance_groups, k.beta_groups.minCoeff(), k.beta_groups.maxCoeff(), term,
            k.beta * r.gains.disturbance_scale.squaredNorm());
      }
    }
  }
  if (r.summary.is_certified()) {
    out << fmt::format("CERTIFIED: mu = {:.6f}: |z[k]|^2 <= mu1 (1 - alpha)^k V[0] + mu^2 |w|_inf^2 on region '{}'\n",
                       r.gains.mu, r.region.name);
    if (!o.out.empty()) {
      design::WriteGainFile(r.gains, outputs.StageFile(o.out, "--out").string());
      out << "wrote " << o.out << "\n";
    }
    if (!o.mat.empty()) {
      design::WriteGainMat(r.gains, outputs.StageFile(o.mat, "--mat").string());
      out << "wrote " << o.mat << "\n";
    }
    for (const ExtraOutput& e : also) {
      outputs.StageFile(e.path, e.option, e.contents);
      out << "wrote " << e.path << "\n";
    }
    outputs.Commit();
    return kExitSuccess;
  }
  outputs.Commit();
  out << r.refutation;
  if (!o.out.empty()) out << "no gain file written (" << o.out << ")\n";
  return r.summary.status == design::DesignStatus::kSolverFailed ? kExitFailure : kExitRefuted;
}

}  // namespace rampart::cli
