// `rampart estimate`: run the observer of a gain file and/or the UKF on measurements
// from a file (include/rampart/verify/replay.h, docs/file-formats.md "Measurement CSV").
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/io/file.h"
#include "rampart/design/gain_file.h"
#include "sensor_periods.h"
#include "training_runs.h"
#include "verify_cli.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/scenario.h"
#include "rampart/model/simulator.h"
#include "rampart/model/multirate.h"
#include "rampart/verify/estimation_study.h"
#include "rampart/verify/projection.h"
#include "rampart/verify/replay.h"

namespace rampart::cli {
namespace {

struct EstimateOptions {
  std::string gains, measurements, inputs, truth, scenario, out;
  std::string filter = "both";
  std::string initial = "zero";
  double effective_vehicle_length = 5.0;
  double jam_spacing = 7.5;
  double ukf_process_noise = 1e-3, ukf_measurement_noise = 1e-3, ukf_initial_covariance = 1e-4;
  bool no_range_check = false;
  bool quiet = false;
  bool allow_uncertified = false;
  bool projection = false;
  bool baselines = false;
  std::vector<double> sensor_periods_s;
  verify::EnsembleKalmanOptions enkf;
  std::vector<std::string> training_dirs;  ///< --baselines: the UKF and EnKF tuned on these runs
  std::vector<double> training_periods_s;  ///< their sensor periods [s]; empty: --sensor-periods
};

namespace fs = std::filesystem;

// The training runs of --baselines --training, read before any work: other data than the
// test run (not its measurement file, nor a copy of it or of its truth), the readers and
// the causal aggregation of the test run (docs/verification.md, "Baselines").
std::vector<verify::TrainingRun> LoadEstimateTraining(const EstimateOptions& o, const model::Scenario& s,
                                              const verify::MeasurementReadOptions& read, const Eigen::VectorXd& x0) {
  if (o.training_dirs.empty()) {
    if (!o.training_periods_s.empty())
      throw InputError("--training-periods", "", "only with --training DIR", "no --training");
    return {};
  }
  if (!o.baselines)
    throw InputError("--training", "", "only with --baselines (the runs tune the baselines' UKF and EnKF)",
                     "no --baselines");
  CheckTrainingDirectories(o.training_dirs, "--training");
  const std::pair<std::string, std::string> test_files[] = {{"measurements.csv", o.measurements},
                                                            {"states.csv", o.truth}};
  for (const auto& [name, test] : test_files) {
    if (test.empty()) continue;
    const std::string test_data = io::ReadFile(test);
    for (const std::string& d : o.training_dirs) {
      const fs::path f = fs::path(d) / name;
      if (!fs::is_regular_file(f)) continue;  // the reader names it
      if (fs::equivalent(f, test) || io::ReadFile(f) == test_data)
        throw InputError(f.string(), "", fmt::format("a training run other than the test run ({})", test),
                         fs::equivalent(f, test) ? "the same file" : "the same data");
    }
  }
  const std::vector<double>& periods = o.training_periods_s.empty() ? o.sensor_periods_s : o.training_periods_s;
  std::vector<verify::TrainingRun> runs;
  for (const std::string& d : o.training_dirs)
    runs.push_back(LoadTrainingRun(d, s, periods, o.training_periods_s.empty() ? "--sensor-periods" : "--training-periods",
                                   "--training", x0, read));
  return runs;
}

std::string EstimatesCsv(const model::Network& net, const Eigen::MatrixXd& x) {
  const std::vector<std::string> cols = model::StateColumnNames(net);
  std::string out;
  for (size_t c = 0; c < cols.size(); ++c) out += (c ? "," : "") + cols[c];
  out += "\n";
  for (int k = 0; k < x.cols(); ++k) {
    out += fmt::format("{},{:.17g}", k, k * net.time_step);
    for (int j = 0; j < x.rows(); ++j) out += fmt::format(",{:.17g}", x(j, k));
    out += "\n";
  }
  return out;
}

// Baselines on the same readings and inputs (docs/verification.md, "Baselines"): the UKF's
// and EnKF's Q, R by the UKF grid on the training runs, or the given ones. Adds them and the
// tuning record to `summary` (JSON) and prints the table.
std::vector<verify::EstimatorResult> RunBaselines(const EstimateOptions& o, const model::ActmModel& model,
                                                  const model::Scenario& scenario, const verify::EstimatorData& data,
                                                  const model::SensorSchedule& schedule, const design::GainFile* gains,
                                                  const std::vector<verify::TrainingRun>& training,
                                                  std::string* summary) {
  verify::EstimationStudyOptions so;
  so.projection = o.projection;
  so.enkf = o.enkf;
  so.enkf.process_noise_variance = o.ukf_process_noise;
  so.enkf.measurement_noise_variance = o.ukf_measurement_noise;
  so.paper_ukf.initial_covariance_variance = o.ukf_initial_covariance;
  verify::EstimationStudy table;
  table.scenario_name = scenario.name;
  if (!training.empty()) {
    table.tuning = verify::TuneUkf(model, training, so, o.quiet ? nullptr : &std::cerr);
  } else {
    table.tuning.best_q = o.ukf_process_noise;
    table.tuning.best_r = o.ukf_measurement_noise;
  }
  table.results = verify::RunEstimators(model, verify::GeometryOf(scenario, schedule, false), data, gains, so,
                                        &table.tuning, nullptr);
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(*summary);
  j["baselines"] = nlohmann::ordered_json::parse(table.ToJson())["estimators"];
  j["ukf_tuning"] = nlohmann::ordered_json::parse(table.tuning.ToJson());
  *summary = j.dump(2) + "\n";
  if (!o.quiet) {
    std::cout << table.Table();
    if (table.tuning.is_tuned())
      std::cout << table.tuning.Table();
    else
      std::cout << fmt::format("  UKF and EnKF Q, R given (--ukf-process-noise {:.0e}, --ukf-measurement-noise {:.0e}), "
                               "not tuned: --training DIR tunes them on training runs\n",
                               o.ukf_process_noise, o.ukf_measurement_noise);
    std::cout << table.Targets();
  }
  return table.results;
}

void RunEstimate(const EstimateOptions& o, CommandResult& result) {
  io::CheckOutputDirectory(o.out, "--out");
  const bool want_observer = o.filter == "observer" || o.filter == "both";
  const bool want_ukf = o.filter == "ukf" || o.filter == "both";
  design::GainFile gains;
  model::Scenario scenario;
  if (!o.gains.empty()) {
    // The scenario of the gain file, or --scenario (same states and sensors).
    const design::LoadedGains loaded = LoadGainsForRun(o.gains, o.scenario, o.allow_uncertified);
    gains = loaded.gains;
    scenario = loaded.scenario();
  } else if (want_observer) {
    throw InputError("--gains", "", "a gain file for --filter observer or both", "none");
  } else if (!o.scenario.empty()) {
    scenario = model::LoadScenario(o.scenario);
  } else {
    throw InputError("--scenario", "", "a scenario (or --gains) to know the network and sensors", "none");
  }
  const model::Network& net = scenario.network;
  const int n = net.NumStates(), p = scenario.sensors.NumSensors();
  verify::MeasurementReadOptions read;
  read.effective_vehicle_length_m = o.effective_vehicle_length;
  read.jam_spacing_m = o.jam_spacing;
  read.range_check = !o.no_range_check;
  verify::MeasurementSeries m = verify::ReadMeasurementCsv(o.measurements, net, scenario.sensors, read);
  // Per-step values aggregated causally: each sensor's mean over its period, usable from
  // the step after the period ends (model/multirate.h).
  const model::SensorSchedule schedule = ApplySensorPeriods(o.sensor_periods_s, p, net.time_step, "--sensor-periods", &m);
  std::string enkf_error;
  if (o.baselines && !o.enkf.IsValid(&enkf_error)) throw InputError("--enkf-ensemble-size/--enkf-inflation", "", enkf_error);
  for (const std::string& w : m.warnings) std::cerr << "rampart: warning: " << w << "\n";
  const int K = m.last_step;
  if (K < 1) throw InputError(o.measurements, "rows", "measurements for at least two steps", "one");
  model::InputProfile inputs;
  if (!o.inputs.empty()) {
    inputs = verify::ReadInputCsvWithUnits(o.inputs, net, K, scenario.split_ratio, scenario.xi);
  } else {
    model::Scenario s = scenario;
    s.steps = std::max(s.steps, K);
    inputs = s.BuildInputProfile();
  }
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(n);
  if (o.initial == "scenario") x0 = scenario.initial_state;
  Eigen::MatrixXd truth;
  if (!o.truth.empty()) {
    truth = verify::ReadStatesCsv(o.truth, net);
    if (truth.cols() < K + 1)
      throw InputError(o.truth, "rows", fmt::format("at least {} states (steps 0..{})", K + 1, K),
                       std::to_string(truth.cols()));
    truth.conservativeResize(Eigen::NoChange, K + 1);
  }
  if (o.baselines && !truth.size()) throw InputError("--baselines", "", "a --truth file to score the baselines against", "none");
  const std::vector<verify::TrainingRun> training = LoadEstimateTraining(o, scenario, read, x0);
  const model::ActmModel model(net);
  const std::vector<int> states = scenario.sensors.StateIndices(net);
  std::unique_ptr<verify::ReplayRun> obs, ukf;
  std::unique_ptr<verify::ErrorReport> obs_err, ukf_err;
  std::unique_ptr<verify::PNormBoxProjector> projector;
  if (want_observer && o.projection)
    projector = std::make_unique<verify::PNormBoxProjector>(gains.P, Eigen::VectorXd::Zero(n), net.JamDensities());
  std::optional<model::GainSelector> selector;  // the gain file's schedule (model/gain_schedule.h)
  if (want_observer && gains.schedule.present()) selector.emplace(gains.L, gains.region.upper, gains.schedule);
  if (want_observer) {
    obs = std::make_unique<verify::ReplayRun>(verify::ReplayObserver(model, gains.L, states, inputs, m.y, x0,
                                                                     projector.get(), selector ? &*selector : nullptr));
    if (truth.size()) obs_err = std::make_unique<verify::ErrorReport>(verify::CompareWithTruth(obs->estimates, truth, net.num_sections));
  }
  if (want_ukf) {
    verify::UnscentedKalmanFilter::Options uo;
    uo.process_noise_variance = o.ukf_process_noise;
    uo.measurement_noise_variance = o.ukf_measurement_noise;
    uo.initial_covariance_variance = o.ukf_initial_covariance;
    uo.state_lower = Eigen::VectorXd::Zero(n);
    uo.state_upper = net.JamDensities();
    ukf = std::make_unique<verify::ReplayRun>(verify::ReplayUkf(model, uo, states, inputs, m.y, x0));
    if (truth.size()) ukf_err = std::make_unique<verify::ErrorReport>(verify::CompareWithTruth(ukf->estimates, truth, net.num_sections));
  }
  std::string summary =
      verify::ReplaySummaryJson(scenario, m, o.measurements, obs.get(), ukf.get(), obs_err.get(), ukf_err.get());
  std::vector<verify::EstimatorResult> baselines;
  if (o.baselines)
    baselines = RunBaselines(o, model, scenario, {inputs, m.y, truth, x0}, schedule, want_observer ? &gains : nullptr,
                             training, &summary);
  model::WriteDirectoryAtomically(o.out, [&](const fs::path& dir) {
    for (const auto& r : baselines)
      if (r.key != "observer") model::WriteFileAtomically(dir / ("estimates_" + r.key + ".csv"), EstimatesCsv(net, r.estimates));
    if (obs) model::WriteFileAtomically(dir / "estimates_observer.csv", EstimatesCsv(net, obs->estimates));
    if (ukf) model::WriteFileAtomically(dir / "estimates_ukf.csv", EstimatesCsv(net, ukf->estimates));
    model::WriteFileAtomically(dir / "summary.json", summary);
  });
  if (!o.quiet) {
    const auto counts = m.Counts();
    std::int64_t used = 0, skipped = 0;
    for (const auto& c : counts)
      for (int r = 0; r < verify::kNumSkipReasons; ++r) (r == 0 ? used : skipped) += c[r];
    std::cout << fmt::format("{} steps, {} sensors: {} readings used, {} skipped (see summary.json)\n", K, p, used, skipped);
    if (obs) std::cout << fmt::format("observer: {:.3f} s{}\n", obs->seconds,
                                      obs_err ? fmt::format(", paper RMSE {:.4f}", obs_err->paper_rmse) : "");
    if (ukf) std::cout << fmt::format("UKF: {:.3f} s{}\n", ukf->seconds,
                                      ukf_err ? fmt::format(", paper RMSE {:.4f}", ukf_err->paper_rmse) : "");
  }
  result.exit_code = kExitSuccess;
}

}  // namespace

void RegisterEstimate(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<EstimateOptions>();
  CLI::App* sub = app.add_subcommand(
      "estimate",
      "Run the observer of a gain file and/or the UKF on time-stamped measurements (docs/file-formats.md, "
      "\"Measurement CSV\"): missing, NaN, out-of-range or flagged readings skip that sensor's correction at that "
      "step and are counted. Writes estimates_observer.csv, estimates_ukf.csv and summary.json into DIR. Exit 0, "
      "2 on bad input (time out of order or off the grid, unknown sensor, ...).");
  sub->add_option("--gains", o->gains, "gain file (JSON) whose observer runs; its scenario gives network and sensors");
  sub->add_option("--measurements", o->measurements, "measurement CSV")->required();
  sub->add_option("--inputs", o->inputs, "input CSV (f_in, f_out, fhat_j, fcheck_l, ...); default: the scenario's inputs");
  sub->add_option("--scenario", o->scenario, "scenario JSON overriding the gain file's (same network size)");
  sub->add_option("--truth", o->truth, "true states CSV: adds the paper's RMSE and per-state RMS to summary.json");
  sub->add_option("--filter", o->filter, "observer, ukf or both (default both)")
      ->check(CLI::IsMember({"observer", "ukf", "both"}));
  sub->add_option("--initial-estimate", o->initial, "zero (default) or scenario (its initial_state)")
      ->check(CLI::IsMember({"zero", "scenario"}));
  sub->add_option("--effective-vehicle-length", o->effective_vehicle_length,
                  "occupancy (%) to density: rho = lanes occupancy / (100 L), L in m (default 5)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--jam-spacing", o->jam_spacing,
                  "an occupancy reads at most lanes / S veh/m (a vehicle standing on the loop), S in m >= L (default "
                  "7.5: a 5 m car and a 2.5 m gap)");
  sub->add_flag("--no-range-check", o->no_range_check,
               "use readings outside [0, rho_m] (simulated data with Gaussian noise) instead of skipping them");
  sub->add_option("--ukf-process-noise", o->ukf_process_noise, "UKF Q = q I (default 1e-3, the paper's)")->check(CLI::PositiveNumber);
  sub->add_option("--ukf-measurement-noise", o->ukf_measurement_noise, "UKF R = r I (default 1e-3)")->check(CLI::PositiveNumber);
  sub->add_option("--ukf-initial-covariance", o->ukf_initial_covariance, "UKF P0 = s I (default 1e-4)")->check(CLI::PositiveNumber);
  sub->add_flag("--projection", o->projection,
                "project the observer's estimate onto [0, rho_m] in its certificate's P-norm after every step");
  sub->add_option("--sensor-periods", o->sensor_periods_s,
                  "sensor periods [s] (one for all, or one per sensor): the file's per-step values are averaged "
                  "over each period and used from the step after it ends (causal multi-rate readings)")
      ->delimiter(',');
  sub->add_flag("--baselines", o->baselines,
                "also run open loop, interpolation, holding the upstream detector, adaptive smoothing, the UKF "
                "with the paper's settings, the UKF with standard sigma points and an EnKF on the same data, their "
                "Q, R tuned on --training runs (else the given --ukf-process-noise / --ukf-measurement-noise, "
                "labelled given); needs --truth");
  sub->add_option("--training", o->training_dirs,
                  "with --baselines: a training run on disk (states.csv, inputs.csv, measurements.csv; not the test "
                  "run), repeatable; the UKF's q, r grid is scored on each and the least mean RMSE chosen, as "
                  "tune-observer scores the observer");
  sub->add_option("--training-periods", o->training_periods_s,
                  "the training readings' sensor periods [s] (one for all or one per sensor; default: "
                  "--sensor-periods)")
      ->delimiter(',');
  sub->add_option("--enkf-ensemble-size", o->enkf.ensemble_size, "EnKF members (default 50, at least 2)");
  sub->add_option("--enkf-inflation", o->enkf.inflation, "EnKF multiplicative inflation (default 1.02)");
  sub->add_option("--enkf-seed", o->enkf.seed, "EnKF seed (default 1)");
  sub->add_option("--out", o->out, "output directory (created, or replaced atomically if rampart wrote it)")->required();
  sub->add_flag("--quiet", o->quiet, "print nothing on success");
  AddAllowUncertified(sub, &o->allow_uncertified);
  sub->callback([o, &result]() { RunEstimate(*o, result); });
}

}  // namespace rampart::cli
