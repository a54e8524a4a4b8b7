// Sweep items: certify, design, verify shards and estimates, each one row (docs/sweeps.md).
#include <algorithm>
#include <chrono>
#include <filesystem>

#include <fmt/format.h>

#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/noise_weights.h"
#include "rampart/model/input_error.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/scenario.h"
#include "rampart/model/weights_horizon.h"
#include "rampart/verify/coverage_check.h"
#include "rampart/verify/estimation_study.h"
#include "rampart/sweep/sweep.h"

namespace rampart::sweep {

using verify::InputMode;
using verify::ObserverProjection;
using verify::RunVerification;
using verify::VerifyOptions;
using verify::VerifySummary;

design::DesignRequest MakeDesignRequest(const SweepSpec& spec, const SweepItem& item,
                                        const design::DesignContext& context) {
  design::DesignRequest request;
  const model::Network& net = context.scenario.network;
  if (!item.layout.empty() && spec.design.weights_from.empty())
    request.sensors = design::ParseSensorList(item.layout, net);
  if (spec.design.weights_from == "protocol") {
    design::NoiseWeightOptions wo;
    wo.horizon_steps = spec.design.weights_horizon;
    if (wo.horizon_steps == 0 && context.scenario.estimation.present)
      wo.horizon_steps = model::ProtocolWeightsHorizon(context.scenario);
    request.problem.weights = design::NoiseWeightsFromProtocol(context.scenario, wo);
  }
  request.region = design::MakeRegionForProfile(item.region, model::ActmModel(net), context);
  request.problem.z_scale = spec.design.z_scale;
  request.problem.p_bandwidth_cells = spec.design.p_bandwidth;
  request.problem.gain_radius_cells = spec.design.gain_radius;
  if (spec.design.solver_max_iterations > 0)
    request.design.backend.solver.max_iterations = spec.design.solver_max_iterations;
  if (!design::FromString(item.formulation, &request.design.formulation))
    throw InputError(spec.source, "formulation", "printed, derived or multiplier", item.formulation);
  request.design.alpha = item.alpha;
  request.design.mu1 = spec.design.mu1;
  request.design.margin_factor = spec.design.margin_factor;
  request.design.solve_margin_factor = std::max(request.design.solve_margin_factor, 10.0 * spec.design.margin_factor);
  request.search = spec.task == SweepTask::kDesign && spec.design.search;
  request.find_witnesses = spec.design.find_witnesses;
  request.witness_options.samples = spec.design.witness_samples;
  request.witness_options.seed = static_cast<unsigned>(item.seed & 0xffffffffu);
  std::string error;
  if (!request.design.IsValid(&error)) throw InputError(spec.source, "design", error);
  return request;
}

namespace {

using Row = nlohmann::ordered_json;

/// A row with every column of the spec, null until set.
Row EmptyRow(const SweepSpec& spec, const SweepItem& item) {
  Row row;
  for (const std::string& c : spec.Columns()) row[c] = nullptr;
  row["item"] = item.index;
  row["key"] = item.Key();
  return row;
}

std::string FirstLine(const std::string& text) {
  const size_t end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

bool IsComponentwise(const SweepSpec& spec) {
  return spec.task == SweepTask::kEstimate && spec.estimate.run == "componentwise";
}

design::DesignContext ContextOf(const SweepSpec& spec, const SweepItem& item) {
  model::Scenario s = item.scenario.empty() ? model::DefaultScenario() : model::LoadScenario(item.scenario);
  // Weighted designs: the layout becomes the scenario's own, since the weights, and the
  // recheck that derives them again, are those of the scenario's sensors.
  // Componentwise: so too, since the gain file's scenario must be the one the coverage
  // runs on (a `rampart verify --protocol` of the gain file reruns the item's runs).
  if ((!spec.design.weights_from.empty() || IsComponentwise(spec)) && !item.layout.empty())
    s = model::WithSensorLayout(s, design::ParseSensorList(item.layout, s.network));
  return design::MakeDesignContext(s);
}

// Certify or design one item into its row; returns the outcome (gains when certified).
design::DesignOutcome RunDesignItem(const SweepSpec& spec, const SweepItem& item, const design::DesignContext& context,
                                    Row* row) {
  (*row)["scenario"] = item.scenario.empty() ? "(paper case study)" : item.scenario;
  (*row)["region"] = item.region;
  (*row)["formulation"] = item.formulation;
  (*row)["alpha"] = item.alpha;
  (*row)["seed"] = item.seed;
  (*row)["layout"] = item.layout;
  const design::DesignRequest request = MakeDesignRequest(spec, item, context);
  const design::DesignOutcome out = design::RunDesign(context, request);
  (*row)["layout"] = design::FormatSensorList(out.layout);
  (*row)["num_sensors"] = out.layout.NumSensors();
  if (out.search && out.search->found) (*row)["alpha"] = out.search->best_alpha;
  std::string witnesses;
  for (const design::DecouplingWitness& w : out.witnesses)
    witnesses += (witnesses.empty() ? "" : " ") + design::StateToken(context.scenario.network, w.state);
  (*row)["witnesses"] = witnesses;
  if (out.summary.is_certified()) {
    (*row)["status"] = "certified";
    (*row)["mu"] = out.gains.mu;
    (*row)["message"] = "";
    if (spec.task == SweepTask::kDesign && !spec.gains_dir.empty()) {
      std::filesystem::create_directories(spec.gains_dir);
      const std::string path = (std::filesystem::path(spec.gains_dir) / fmt::format("item-{}.json", item.index)).string();
      design::WriteGainFile(out.gains, path);
      (*row)["gain_file"] = path;
    }
    return out;
  }
  (*row)["status"] = out.summary.status == design::DesignStatus::kSolverFailed ? "failed" : "refuted";
  (*row)["message"] = FirstLine(out.refutation.empty() ? out.summary.message : out.refutation);
  return out;
}

// The componentwise bound's coverage of a certified gain along the protocol's runs
// (verify/coverage_check.h; docs/lmi-derivations.md, "Componentwise bound").
void RunComponentwiseCoverage(const SweepEstimateOptions& e, const model::Scenario& scenario,
                              const model::GainFile& gains, Row* row) {
  verify::CoverageOptions co;
  co.runs = e.runs;
  co.steps = e.steps > 0 ? e.steps : std::max(1, scenario.steps);
  co.seed = e.seed;
  co.threads = 1;  // the runner runs items in parallel
  co.claim_level_veh_per_km = e.claim_level_veh_per_km;
  co.projection = false;
  co.componentwise = true;
  co.componentwise_window = e.componentwise_window;
  const verify::CoverageSummary s = verify::RunCoverageCheck(scenario, gains, co);
  const verify::ComponentwiseTotals& c = s.componentwise;
  (*row)["run"] = e.run;
  (*row)["runs"] = co.runs;
  (*row)["steps"] = co.steps;
  (*row)["run_seed"] = co.seed;
  (*row)["claim_level_veh_per_km"] = co.claim_level_veh_per_km;
  (*row)["componentwise_coverage"] = s.steps > 0 ? static_cast<double>(c.claim_steps) / s.steps : 0.0;
  (*row)["mean_bound_veh_per_km"] = s.steps > 0 ? c.bound_sum / s.steps : 0.0;
  (*row)["congested_steps"] = s.congested_steps;
  (*row)["congested_claim_steps"] = c.congested_claim_steps;
  (*row)["componentwise_violations"] = c.violations;
}

// Certify the item, then score its observer (and the estimators asked for) on a run of
// the scenario's estimation protocol with the item's layout (docs/sweeps.md, "Estimate").
void RunEstimateItem(const SweepSpec& spec, const SweepItem& item, Row* row) {
  const design::DesignContext context = ContextOf(spec, item);
  const design::DesignOutcome out = RunDesignItem(spec, item, context, row);
  if (!out.summary.is_certified()) return;
  const model::Scenario scenario = model::WithSensorLayout(context.scenario, out.layout);
  if (!scenario.estimation.present)
    throw InputError(item.scenario.empty() ? "(paper case study)" : item.scenario, "estimation",
                     "an estimation section (task estimate scores on the protocol's runs)");
  const SweepEstimateOptions& e = spec.estimate;
  if (e.run == "componentwise") {
    RunComponentwiseCoverage(e, scenario, out.gains, row);
    return;
  }
  verify::EstimationStudyOptions o;
  o.estimators = e.estimators;
  o.projection = e.projection;
  std::vector<verify::EstimatorResult> results;
  if (e.run == "training") {
    const model::ActmModel model(scenario.network);
    const model::ProtocolRun run = model::SimulateProtocol(scenario, scenario.estimation.training_seed);
    const verify::SensorGeometry g = verify::GeometryOf(scenario, run.schedule, false);
    const Eigen::VectorXd x0 = o.initial_density_fraction * scenario.network.CriticalDensities();
    results = verify::RunEstimators(model, g, {run.estimator_inputs, run.readings, run.truth.states, x0}, &out.gains,
                                    o, nullptr, nullptr);
    (*row)["run_seed"] = scenario.estimation.training_seed;
  } else {
    results = verify::RunEstimationStudy(scenario, &out.gains, o).results;
    (*row)["run_seed"] = scenario.seed;
  }
  (*row)["run"] = e.run;
  for (const verify::EstimatorResult& r : results) {
    if (r.key != "observer") {
      (*row)["rmse_" + r.key] = r.metrics.rmse;
      continue;
    }
    (*row)["rmse"] = r.metrics.rmse;
    (*row)["sections_rmse"] = r.metrics.sections_rmse;
    (*row)["free_rmse"] = r.metrics.free_rmse;
    (*row)["congested_rmse"] = r.metrics.congested_rmse;
    (*row)["mae"] = r.metrics.mae;
  }
}

model::Scenario ScenarioOf(const design::GainFile& gains, const std::string& path) {
  if (gains.scenario_json.empty()) return model::DefaultScenario();
  return model::ParseScenario(gains.scenario_json, path + ": scenario_json");
}

}  // namespace

VerifySummary RunVerifyShard(const VerifyCampaign& c, int first_run, int runs, int threads) {
  const design::GainFile gains = design::ReadGainFile(c.gains);
  const model::Scenario scenario = ScenarioOf(gains, c.gains);
  const design::DesignContext context = design::MakeDesignContext(scenario);
  const model::ActmModel model(scenario.network);
  const int n = model.num_states();
  if (gains.L.rows() != n || gains.P.rows() != n || gains.C.cols() != n)
    throw InputError(c.gains, "L", std::to_string(n) + " rows (the scenario's n)", std::to_string(gains.L.rows()));
  VerifyOptions vo = c.options;
  vo.first_run = first_run;
  vo.runs = runs;
  vo.threads = threads;
  vo.input_mode = c.inputs == "uniform" ? InputMode::kUniform : InputMode::kGenerator;
  vo.generator = scenario.generator;
  if (c.no_episodes) {
    vo.generator.bottlenecks.clear();
    vo.generator.demand_peaks.clear();
  }
  vo.project_true_state = !c.no_projection;
  vo.observer_projection = c.observer == "physical-box" ? ObserverProjection::kPhysicalBox
                           : c.observer == "region-box" ? ObserverProjection::kRegionBox
                                                        : ObserverProjection::kNone;
  std::string error;
  if (!vo.IsValid(&error)) throw InputError("verify options", "", error);
  try {
    return RunVerification(model, gains, context.inputs, vo);
  } catch (const InputError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    // The gain file's numbers do not fit (alpha, mu, sizes, region): name the file.
    throw InputError(c.gains, "", e.what());
  }
}

VerifySummary VerifyTotalsFromRow(const nlohmann::ordered_json& row) {
  VerifySummary s;
  s.options.runs = row.at("runs").get<int>();
  s.worst_ratio = row.at("worst_ratio").get<double>();
  s.worst_run = row.at("worst_run").get<int>() - 1;
  s.worst_step = row.at("worst_step").get<int>();
  s.violations = row.at("violations").get<int64_t>();
  s.runs_with_violation = row.at("runs_with_violation").get<int>();
  s.covered_steps = row.at("covered_steps").get<int64_t>();
  s.uncovered_steps = row.at("uncovered_steps").get<int64_t>();
  s.runs_left_region = row.at("runs_left_region").get<int>();
  s.runs_true_state_left = row.at("runs_true_state_left").get<int>();
  s.uncovered_worst_ratio = row.at("uncovered_worst_ratio").get<double>();
  s.uncovered_violations = row.at("uncovered_violations").get<int64_t>();
  s.projected_steps = row.at("projected_steps").get<int64_t>();
  s.projection_expansions = row.at("projection_expansions").get<int64_t>();
  return s;
}

nlohmann::ordered_json RunSweepItem(const SweepSpec& spec, const SweepItem& item) {
  const auto start = std::chrono::steady_clock::now();
  Row row = EmptyRow(spec, item);
  try {
    if (spec.task == SweepTask::kVerify) {
      row["gains"] = spec.verify.gains;
      row["first_run"] = item.first_run;
      row["runs"] = item.runs;
      row["steps"] = spec.verify.options.steps;
      row["seed"] = item.seed;
      const VerifySummary s = RunVerifyShard(spec.verify, item.first_run, item.runs, 1);
      row["status"] = s.has_violation() ? "violated" : "ok";
      row["worst_ratio"] = s.worst_ratio;
      row["worst_run"] = s.worst_run + 1;
      row["worst_step"] = s.worst_step;
      row["violations"] = s.violations;
      row["runs_with_violation"] = s.runs_with_violation;
      row["covered_steps"] = s.covered_steps;
      row["uncovered_steps"] = s.uncovered_steps;
      row["runs_left_region"] = s.runs_left_region;
      row["runs_true_state_left"] = s.runs_true_state_left;
      row["uncovered_worst_ratio"] = s.uncovered_worst_ratio;
      row["uncovered_violations"] = s.uncovered_violations;
      row["projected_steps"] = s.projected_steps;
      row["projection_expansions"] = s.projection_expansions;
      row["message"] = s.message;
    } else if (spec.task == SweepTask::kEstimate) {
      RunEstimateItem(spec, item, &row);
    } else {
      RunDesignItem(spec, item, ContextOf(spec, item), &row);
    }
  } catch (const std::exception& e) {
    // A failing item is a row, never the end of the sweep.
    row["status"] = "error";
    row["message"] = e.what();
  }
  row["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return row;
}

}  // namespace rampart::sweep
