// The estimation study: observer against the baselines on a training and a test run
// (include/rampart/verify/estimation_study.h, docs/verification.md "Estimation study").
#include "rampart/verify/estimation_study.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "verify_detail.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/verify/figures.h"
#include "rampart/verify/metrics.h"
#include "rampart/verify/observer_tuning.h"
#include "rampart/verify/projection.h"
#include "rampart/verify/replay.h"

namespace rampart::verify {
namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

UnscentedKalmanFilter::Options StandardUkf(const model::Network& net, double q, double r) {
  UnscentedKalmanFilter::Options o;
  o.alpha = 1.0;
  o.beta = 2.0;
  o.kappa = 0.0;
  o.process_noise_variance = q;
  o.measurement_noise_variance = r;
  o.initial_covariance_variance = 1e-4;
  o.state_lower = Eigen::VectorXd::Zero(net.NumStates());
  o.state_upper = net.JamDensities();
  return o;
}

using detail::ToVector;

// The observer row's one-line settings: the gain file and, with a schedule, its classes.
std::string ObserverSettings(const model::GainFile& g, bool projection) {
  const model::GainSchedule& s = g.schedule;
  return fmt::format("gain file: formulation {}, region {}, mu = {:.4g}{}{}", g.formulation, g.region.name, g.mu,
                     projection ? ", P-norm projection onto [0, rho_m]" : "",
                     s.fitted()    ? fmt::format(", {} gain rows fitted to the training runs (lambda {:g}, radius {})",
                                                 s.row_gains.size(), s.regularisation, s.neighbourhood_radius)
                     : s.present() ? fmt::format(", schedule of {} classes (q = {:.0e}, r = {:.0e}, H = {})",
                                                 s.classes.size(), s.process_noise_variance,
                                                 s.measurement_noise_variance, s.correction_interval_steps)
                                   : "");
}

}  // namespace

EstimationMetrics ComputeMetrics(const model::Network& net, const Eigen::Ref<const Eigen::MatrixXd>& truth,
                                 const Eigen::Ref<const Eigen::MatrixXd>& estimates) {
  if (truth.rows() != estimates.rows() || truth.cols() != estimates.cols() || truth.cols() < 2 ||
      truth.rows() != net.NumStates())
    throw std::invalid_argument(fmt::format("ComputeMetrics: truth {} x {}, estimates {} x {}", truth.rows(),
                                            truth.cols(), estimates.rows(), estimates.cols()));
  const int K = static_cast<int>(truth.cols()) - 1, N = net.num_sections;
  const Eigen::MatrixXd e = truth.rightCols(K) - estimates.rightCols(K);
  EstimationMetrics m;
  m.per_state_rms = PerStateRms(e);
  m.rmse = m.per_state_rms.sum();
  m.sections_rmse = m.per_state_rms.head(N).sum();
  m.mae = e.cwiseAbs().mean();
  m.per_section_free_rms = Eigen::VectorXd::Zero(N);
  m.per_section_congested_rms = Eigen::VectorXd::Zero(N);
  double free_abs = 0.0, cong_abs = 0.0;
  for (int i = 0; i < N; ++i) {
    const double rc = net.CriticalDensity(i);
    for (int k = 0; k < K; ++k) {
      const double err = e(i, k);
      if (truth(i, k + 1) > rc) {
        m.per_section_congested_rms[i] += err * err;
        cong_abs += std::fabs(err);
        ++m.congested_cells;
      } else {
        m.per_section_free_rms[i] += err * err;
        free_abs += std::fabs(err);
        ++m.free_cells;
      }
    }
  }
  m.per_section_free_rms = (m.per_section_free_rms / K).cwiseSqrt();
  m.per_section_congested_rms = (m.per_section_congested_rms / K).cwiseSqrt();
  m.free_rmse = m.per_section_free_rms.sum();
  m.congested_rmse = m.per_section_congested_rms.sum();
  m.free_mae = m.free_cells ? free_abs / m.free_cells : 0.0;
  m.congested_mae = m.congested_cells ? cong_abs / m.congested_cells : 0.0;
  return m;
}

bool EstimationStudyOptions::IsValid(int n, std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (initial_estimate.size() != 0 && (initial_estimate.size() != n || !initial_estimate.allFinite()))
    return fail(fmt::format("initial estimate must have {} finite entries", n));
  if (!(initial_density_fraction >= 0.0 && initial_density_fraction <= 1.0))
    return fail("initial density fraction must be in [0, 1]");
  if (ukf_q_grid.empty() || ukf_r_grid.empty()) return fail("the UKF tuning grid is empty");
  for (double v : ukf_q_grid)
    if (!(v >= 0.0) || !std::isfinite(v)) return fail(fmt::format("UKF tuning grid: q = {} (expected >= 0)", v));
  for (double v : ukf_r_grid)
    if (!(v > 0.0) || !std::isfinite(v)) return fail(fmt::format("UKF tuning grid: r = {} (expected > 0)", v));
  if (!enkf.IsValid(error)) return false;
  if (!adaptive_smoothing.IsValid(error)) return false;
  static const std::vector<std::string> keys = {"observer", "open_loop", "interpolation", "hold_upstream",
                                                "asm",      "ukf_paper", "ukf_tuned",     "enkf"};
  for (const std::string& k : estimators)
    if (std::find(keys.begin(), keys.end(), k) == keys.end())
      return fail(fmt::format("unknown estimator '{}' (known: observer, open_loop, interpolation, hold_upstream, "
                              "asm, ukf_paper, ukf_tuned, enkf)",
                              k));
  return true;
}

bool EstimationStudyOptions::Wants(const std::string& key) const {
  return estimators.empty() || std::find(estimators.begin(), estimators.end(), key) != estimators.end();
}

SensorGeometry GeometryOf(const model::Scenario& scenario, const model::SensorSchedule& schedule, bool instant) {
  SensorGeometry g;
  g.sensor_states = scenario.sensors.StateIndices(scenario.network);
  g.reading_lag_s.assign(g.sensor_states.size(), 0.0);
  if (!instant)
    for (size_t i = 0; i < g.sensor_states.size(); ++i)
      g.reading_lag_s[i] = 0.5 * (schedule.period_steps[i] + 1) * scenario.network.time_step;
  return g;
}

TuningRecord TuneUkf(const model::ActmModel& model, const std::vector<TrainingRun>& runs,
                     const EstimationStudyOptions& o, std::ostream* progress) {
  if (runs.empty()) throw std::invalid_argument("TuneUkf: no training run");
  TuningRecord t;
  for (const TrainingRun& run : runs) t.runs.push_back(run.name);
  std::vector<std::string> labels;
  for (double q : o.ukf_q_grid)
    for (double r : o.ukf_r_grid) {
      std::vector<double> scores;
      for (const TrainingRun& run : runs) {
        const Eigen::MatrixXd& truth = run.truth;
        const int K = static_cast<int>(truth.cols()) - 1;
        const ReplayRun replay =
            ReplayUkf(model, StandardUkf(model.network(), q, r), run.geometry.sensor_states, run.inputs, run.readings, run.x0);
        scores.push_back(PaperRmse(truth.rightCols(K) - replay.estimates.rightCols(K)));
        if (progress)
          *progress << fmt::format("    tuning UKF on {}: q = {:.0e}, r = {:.0e}: RMSE {:.4f}\n", run.name, q, r,
                                   scores.back());
      }
      t.q.push_back(q);
      t.r.push_back(r);
      t.run_rmse.push_back(std::move(scores));
      labels.push_back(fmt::format("q = {:.0e}, r = {:.0e}", q, r));
    }
  // The mean over the runs of verify/observer_tuning.h; its least mean is the choice.
  const ObserverSelection sel = SelectObserverCandidate(t.run_rmse, labels);
  t.training_rmse = sel.mean;
  t.best_training_rmse = std::numeric_limits<double>::infinity();
  if (sel.best_mean >= 0) {
    t.best_q = t.q[sel.best_mean];
    t.best_r = t.r[sel.best_mean];
    t.best_training_rmse = sel.mean[sel.best_mean];
  }
  return t;
}

TuningRecord TuneUkf(const model::ActmModel& model, const SensorGeometry& g, const EstimatorData& data,
                     const EstimationStudyOptions& o, std::ostream* progress, const std::string& name) {
  return TuneUkf(model, {TrainingRun{name, data.inputs, data.readings, data.truth, data.x0, g}}, o, progress);
}

std::string TuningRecord::Source() const {
  std::string names;
  for (const std::string& n : runs) names += (names.empty() ? "" : ", ") + n;
  return fmt::format("grid search on {} training run{} ({})", runs.size(), runs.size() == 1 ? "" : "s", names);
}

std::string TuningRecord::Table() const {
  std::string out = fmt::format("  UKF tuning, {}: RMSE per run and mean (* chosen: least mean)\n", Source());
  for (size_t i = 0; i < q.size(); ++i) {
    out += fmt::format("  {} q = {:.0e}, r = {:.0e}:", q[i] == best_q && r[i] == best_r ? '*' : ' ', q[i], r[i]);
    for (double x : run_rmse[i]) out += fmt::format(" {:.4f}", x);
    out += fmt::format("  mean {:.4f}\n", training_rmse[i]);
  }
  return out;
}

std::string TuningRecord::ToJson() const {
  auto finite = [](const std::vector<double>& v) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (double x : v) a.push_back(std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr));
    return a;
  };
  nlohmann::ordered_json j;
  j["source"] = is_tuned() ? Source() : "given, not tuned";
  j["runs"] = runs;
  j["rule"] = "the least mean paper RMSE over the training runs, standard sigma points (alpha 1, beta 2, kappa 0), "
              "P0 = 1e-4 I";
  j["q"] = q;
  j["r"] = r;
  j["training_rmse"] = finite(training_rmse);
  j["training_rmse_per_run"] = nlohmann::ordered_json::array();
  for (const auto& row : run_rmse) j["training_rmse_per_run"].push_back(finite(row));
  j["best_q"] = best_q;
  j["best_r"] = best_r;
  j["best_training_rmse"] = std::isfinite(best_training_rmse) ? nlohmann::ordered_json(best_training_rmse)
                                                              : nlohmann::ordered_json(nullptr);
  return j.dump();
}

std::vector<EstimatorResult> RunEstimators(const model::ActmModel& model, const SensorGeometry& g,
                                           const EstimatorData& data, const model::GainFile* gains,
                                           const EstimationStudyOptions& o, const TuningRecord* tuning,
                                           std::ostream* progress) {
  const model::InputProfile& inputs = data.inputs;
  const Eigen::Ref<const Eigen::MatrixXd>& y = data.readings;
  const Eigen::Ref<const Eigen::MatrixXd>& truth = data.truth;
  const Eigen::Ref<const Eigen::VectorXd>& x0 = data.x0;
  const model::Network& net = model.network();
  const int n = net.NumStates(), p = static_cast<int>(g.sensor_states.size()), K = static_cast<int>(y.cols()) - 1;
  std::vector<EstimatorResult> out;
  auto add = [&](EstimatorResult r) {
    r.metrics = ComputeMetrics(net, truth, r.estimates);
    r.microseconds_per_step = K > 0 ? 1e6 * r.seconds / K : 0.0;
    if (progress)
      *progress << fmt::format("    {}: RMSE {:.4f}, {:.3f} us per step\n", r.name, r.metrics.rmse, r.microseconds_per_step);
    out.push_back(std::move(r));
  };
  // One timed call of an estimator that returns its estimates.
  auto add_timed = [&](EstimatorResult r, const auto& estimate) {
    const auto begin = std::chrono::steady_clock::now();
    r.estimates = estimate();
    r.seconds = Seconds(begin);
    add(std::move(r));
  };
  // A filter's replay, timed by the replay itself.
  auto add_run = [&](EstimatorResult r, const auto& run) {
    r.estimates = run.estimates;
    r.seconds = run.seconds;
    add(std::move(r));
  };
  // Open loop: the observer's model with L = 0 (also the ramps' fallback below).
  // The cheap estimators run 5 times and report the fastest (on a loaded machine one
  // preemption is longer than their whole run); the filters run once.
  constexpr int kCheapRepetitions = 5;
  auto start = std::chrono::steady_clock::now();
  ReplayRun open;
  double open_seconds = std::numeric_limits<double>::infinity();
  for (int rep = 0; rep < kCheapRepetitions; ++rep) {
    start = std::chrono::steady_clock::now();
    open = ReplayObserver(model, Eigen::MatrixXd::Zero(n, p), g.sensor_states, inputs, y, x0);
    open_seconds = std::min(open_seconds, Seconds(start));
  }
  if (gains && o.Wants("observer")) {
    std::unique_ptr<PNormBoxProjector> projector;
    if (o.projection) projector = std::make_unique<PNormBoxProjector>(gains->P, Eigen::VectorXd::Zero(n), net.JamDensities());
    std::optional<model::GainSelector> selector;
    if (gains->schedule.present()) selector.emplace(gains->L, gains->region.upper, gains->schedule);
    EstimatorResult r;
    r.key = "observer";
    r.name = std::string(selector ? "scheduled observer" : "certified observer") + (o.projection ? " (projected)" : "");
    r.settings = ObserverSettings(*gains, o.projection);
    r.seconds = std::numeric_limits<double>::infinity();
    for (int rep = 0; rep < kCheapRepetitions; ++rep) {
      const ReplayRun run = ReplayObserver(model, gains->L, g.sensor_states, inputs, y, x0, projector.get(),
                                           selector ? &*selector : nullptr);
      r.estimates = run.estimates;
      r.seconds = std::min(r.seconds, run.seconds);
    }
    add(std::move(r));
  }
  if (o.Wants("open_loop")) {
    EstimatorResult r{"open_loop", "open-loop model (L = 0)", "the estimators' inputs, no correction"};
    r.estimates = open.estimates;
    r.seconds = open_seconds;
    add(std::move(r));
  }
  if (o.Wants("interpolation"))
    add_timed(
        EstimatorResult{"interpolation", "linear interpolation",
                        "latest reading per detector, per lane; ramps: own detector or open loop"},
        [&] { return InterpolateDetectors(net, g, y, open.estimates, x0); });
  if (o.Wants("hold_upstream"))
    add_timed(EstimatorResult{"hold_upstream", "hold upstream detector",
                              "latest reading of the nearest detector upstream"},
              [&] { return HoldUpstreamDetector(net, g, y, open.estimates, x0); });
  if (o.Wants("asm")) {
    const AdaptiveSmoothingOptions& a = o.adaptive_smoothing;
    EstimatorResult r{"asm", "adaptive smoothing (causal)",
                      fmt::format("sigma {} m, tau {} s, c_free {:.1f} km/h, c_cong {:.1f} km/h, V_c {:.0f} km/h, dV {:.0f} km/h",
                                  a.sigma_m, a.tau_s, 3.6 * a.c_free_m_per_s, 3.6 * a.c_cong_m_per_s,
                                  3.6 * a.v_crossover_m_per_s, 3.6 * a.v_width_m_per_s)};
    add_timed(std::move(r), [&] { return AdaptiveSmoothing(net, g, y, open.estimates, x0, a); });
  }
  if (o.Wants("ukf_paper")) {
    UnscentedKalmanFilter::Options uo = o.paper_ukf;
    uo.state_lower = Eigen::VectorXd::Zero(n);
    uo.state_upper = net.JamDensities();
    EstimatorResult r{"ukf_paper", "UKF, paper's settings",
                      fmt::format("alpha {}, beta {}, kappa {}, Q = {:.0e} I, R = {:.0e} I, P0 = {:.0e} I", uo.alpha,
                                  uo.beta, uo.kappa, uo.process_noise_variance, uo.measurement_noise_variance,
                                  uo.initial_covariance_variance)};
    add_run(std::move(r), ReplayUkf(model, uo, g.sensor_states, inputs, y, x0));
  }
  const bool tuned = tuning && tuning->is_tuned();
  const double q = tuned ? tuning->best_q : o.enkf.process_noise_variance;
  const double rr = tuned ? tuning->best_r : o.enkf.measurement_noise_variance;
  if (o.Wants("ukf_tuned")) {
    EstimatorResult r{"ukf_tuned", tuned ? "UKF, Q and R tuned" : "UKF, Q and R given",
                      fmt::format("alpha 1, beta 2, kappa 0, Q = {:.0e} I, R = {:.0e} I, P0 = 1e-4 I ({})", q, rr,
                                  tuned ? tuning->Source() : "given, not tuned")};
    add_run(std::move(r), ReplayUkf(model, StandardUkf(net, q, rr), g.sensor_states, inputs, y, x0));
  }
  if (o.Wants("enkf")) {
    EnsembleKalmanOptions eo = o.enkf;
    if (!o.keep_enkf_noise) {
      eo.process_noise_variance = q;
      eo.measurement_noise_variance = rr;
    }
    EstimatorResult r{"enkf", "EnKF",
                      fmt::format("{} members, inflation {}, Q = {:.0e} I, R = {:.0e} I ({}), seed {}", eo.ensemble_size,
                                  eo.inflation, eo.process_noise_variance, eo.measurement_noise_variance,
                                  o.keep_enkf_noise ? "its own" : tuned ? "the tuned UKF's" : "given, not tuned", eo.seed)};
    add_run(std::move(r), RunEnsembleKalman(model, eo, g.sensor_states, inputs, y, x0));
  }
  return out;
}

EstimationStudy RunEstimationStudy(const model::Scenario& scenario, const model::GainFile* gains,
                                   const EstimationStudyOptions& o, std::ostream* progress) {
  const model::Network& net = scenario.network;
  const model::ActmModel model(net);
  const int n = net.NumStates();
  std::string error;
  if (!o.IsValid(n, &error)) throw InputError("estimation study options", "", error);
  if (gains && (gains->L.rows() != n || gains->L.cols() != scenario.sensors.NumSensors()))
    throw InputError("gain file", "L", fmt::format("{} x {} (the scenario's n x p)", n, scenario.sensors.NumSensors()),
                     fmt::format("{} x {}", gains->L.rows(), gains->L.cols()));
  const bool paper = o.paper_setting || !scenario.estimation.present;
  EstimationStudy s;
  s.scenario_name = scenario.name;
  s.num_states = n;
  s.num_sensors = scenario.sensors.NumSensors();
  s.steps = scenario.steps;
  s.test_seed = scenario.seed;
  s.training_seed = paper ? scenario.seed + 1 : scenario.estimation.training_seed;
  if (s.training_seed == s.test_seed)
    throw InputError(scenario.source, "estimation.training_seed",
                     fmt::format("a seed other than the test seed {}", s.test_seed), std::to_string(s.training_seed));
  const model::EstimationProtocol& e = scenario.estimation;
  s.protocol = paper ? fmt::format("paper reproduction: estimators given the true inputs, no process disturbance, "
                                   "every sensor every step, noise variance {:.3g} (std {:.3g}) veh/m",
                                   scenario.noise_variance, std::sqrt(scenario.noise_variance))
                     : fmt::format("inputs {} (noise {:.0f} %, bias up to {:.0f} %), split ratios {} (truth varies "
                                   "{:.0f} %), capacity fluctuation {:.0f} %, process disturbance |d| <= {:.1e} veh/m, "
                                   "reading noise std {:.1e} veh/m",
                                   model::ToString(e.inputs), 100 * e.demand_noise_relative,
                                   100 * e.demand_bias_relative, model::ToString(e.split_ratios),
                                   100 * e.split_ratio_variation_relative, 100 * e.capacity_fluctuation_relative,
                                   e.process_disturbance_veh_per_m, e.measurement_noise_std_veh_per_m);
  if (gains) {
    s.gains_formulation = gains->formulation;
    s.gains_region = gains->region.name;
  }
  Eigen::VectorXd x0 = o.initial_estimate;
  if (x0.size() == 0) x0 = o.initial_density_fraction * net.CriticalDensities();
  if (progress) *progress << fmt::format("  training run (seed {}) and test run (seed {})\n", s.training_seed, s.test_seed);
  const model::ProtocolRun train = model::SimulateProtocol(scenario, s.training_seed, paper);
  const model::ProtocolRun test = model::SimulateProtocol(scenario, s.test_seed, paper);
  s.sensor_periods_steps = test.schedule.period_steps;
  s.max_disturbance = test.max_disturbance;
  const SensorGeometry g = GeometryOf(scenario, test.schedule, paper);
  if (o.Wants("ukf_tuned") || o.Wants("enkf"))
    s.tuning = TuneUkf(model, g, {train.estimator_inputs, train.readings, train.truth.states, x0}, o, progress,
                       fmt::format("seed {}", s.training_seed));
  s.results = RunEstimators(model, g, {test.estimator_inputs, test.readings, test.truth.states, x0}, gains, o,
                            (o.Wants("ukf_tuned") || o.Wants("enkf")) ? &s.tuning : nullptr, progress);
  s.truth = test.truth.states;
  return s;
}

const EstimatorResult* EstimationStudy::Find(const std::string& key) const {
  for (const auto& r : results)
    if (r.key == key) return &r;
  return nullptr;
}

std::string EstimationStudy::Table() const {
  std::string out = fmt::format("  {:<32} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>12}\n", "estimator", "RMSE",
                                "sections", "free", "congested", "MAE", "MAE free", "MAE cong", "us per step");
  for (const auto& r : results) {
    const EstimationMetrics& m = r.metrics;
    out += fmt::format("  {:<32} {:>8.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.2e} {:>9.2e} {:>9.2e} {:>12.3f}\n", r.name,
                       m.rmse, m.sections_rmse, m.free_rmse, m.congested_rmse, m.mae, m.free_mae, m.congested_mae,
                       r.microseconds_per_step);
  }
  return out;
}

std::string EstimationStudy::Targets() const {
  const EstimatorResult* obs = Find("observer");
  if (!obs) return "  targets: no observer in this run\n";
  std::string out;
  auto verdict = [](bool ok) { return ok ? "met" : "MISSED"; };
  const EstimationMetrics& m = obs->metrics;
  for (const char* key : {"open_loop", "interpolation", "hold_upstream", "asm"}) {
    const EstimatorResult* b = Find(key);
    if (!b) continue;
    const bool ok = m.rmse < b->metrics.rmse && m.free_rmse < b->metrics.free_rmse &&
                    (m.congested_cells == 0 || m.congested_rmse < b->metrics.congested_rmse);
    out += fmt::format("  target: observer beats {} overall / free / congested: {} ({:.4f} vs {:.4f}, {:.4f} vs "
                       "{:.4f}, {:.4f} vs {:.4f})\n",
                       b->name, verdict(ok), m.rmse, b->metrics.rmse, m.free_rmse, b->metrics.free_rmse,
                       m.congested_rmse, b->metrics.congested_rmse);
  }
  if (const EstimatorResult* u = Find("ukf_tuned")) {
    if (tuning.is_tuned())
      out += fmt::format("  target: observer RMSE <= tuned UKF's: {} ({:.4f} vs {:.4f})\n",
                         verdict(m.rmse <= u->metrics.rmse), m.rmse, u->metrics.rmse);
    else
      out += fmt::format("  no tuned-UKF target: the UKF's Q and R were given, not tuned on training runs (observer "
                         "{:.4f}, UKF with the given Q, R {:.4f})\n",
                         m.rmse, u->metrics.rmse);
  }
  const double t = std::max(obs->microseconds_per_step, 1e-9);
  for (const auto& [key, factor] : {std::pair<const char*, double>{"ukf_paper", 100.0}, {"ukf_tuned", 100.0}, {"enkf", 10.0}})
    if (const EstimatorResult* u = Find(key))
      out += fmt::format("  target: observer time per step {:.0f}x below {}: {} (ratio {:.0f})\n", factor, u->name,
                         verdict(u->microseconds_per_step / t >= factor), u->microseconds_per_step / t);
  return out;
}

std::string EstimationStudy::BriefReport() const {
  const EstimatorResult* obs = Find("observer");
  const EstimatorResult* u = Find("ukf_tuned");
  return fmt::format("estimation study '{}' (test seed {}, training seed {}): observer RMSE {}, tuned UKF {}", scenario_name,
                     test_seed, training_seed, obs ? fmt::format("{:.4f}", obs->metrics.rmse) : "-",
                     u ? fmt::format("{:.4f}", u->metrics.rmse) : "-");
}

std::string EstimationStudy::FullReport() const {
  std::string out = fmt::format("Estimation on scenario '{}' (n = {}, p = {}, {} steps), test seed {}, training seed {}\n",
                                scenario_name, num_states, num_sensors, steps, test_seed, training_seed);
  out += "  protocol: " + protocol + "\n";
  if (!sensor_periods_steps.empty()) {
    out += "  sensor periods [steps]:";
    for (int p : sensor_periods_steps) out += fmt::format(" {}", p);
    out += "\n";
  }
  out += "  RMSE: the paper's (sum over states of the RMS over k = 1..K) [veh/m]; sections / free / congested: the\n"
         "  same sum over sections, split by the true cell's regime (free^2 + congested^2 = sections^2 per section)\n";
  out += Table();
  for (const auto& r : results) out += fmt::format("  {}: {}\n", r.name, r.settings);
  if (tuning.is_tuned())
    out += fmt::format("  UKF tuning ({}, grid of {}): q = {:.0e}, r = {:.0e}, mean training RMSE {:.4f}\n",
                       tuning.Source(), tuning.q.size(), tuning.best_q, tuning.best_r, tuning.best_training_rmse);
  out += Targets();
  return out;
}

std::string EstimationStudy::ToJson() const {
  nlohmann::ordered_json j;
  j["format"] = "rampart-estimation-study";
  j["format_version"] = 1;
  j["scenario"] = scenario_name;
  j["protocol"] = protocol;
  j["training_seed"] = training_seed;
  j["test_seed"] = test_seed;
  j["steps"] = steps;
  j["sensor_periods_steps"] = sensor_periods_steps;
  j["max_process_disturbance_veh_per_m"] = max_disturbance;
  j["gains"] = {{"formulation", gains_formulation}, {"region", gains_region}};
  j["ukf_tuning"] = nlohmann::ordered_json::parse(tuning.ToJson());
  nlohmann::ordered_json rs = nlohmann::ordered_json::array();
  for (const auto& r : results) {
    const EstimationMetrics& m = r.metrics;
    rs.push_back({{"key", r.key},
                  {"name", r.name},
                  {"settings", r.settings},
                  {"rmse", m.rmse},
                  {"sections_rmse", m.sections_rmse},
                  {"free_rmse", m.free_rmse},
                  {"congested_rmse", m.congested_rmse},
                  {"mae", m.mae},
                  {"free_mae", m.free_mae},
                  {"congested_mae", m.congested_mae},
                  {"free_cells", m.free_cells},
                  {"congested_cells", m.congested_cells},
                  {"per_state_rms", ToVector(m.per_state_rms)},
                  {"per_section_free_rms", ToVector(m.per_section_free_rms)},
                  {"per_section_congested_rms", ToVector(m.per_section_congested_rms)},
                  {"seconds", r.seconds},
                  {"microseconds_per_step", r.microseconds_per_step}});
  }
  j["estimators"] = rs;
  return j.dump(2) + "\n";
}

std::vector<std::string> WriteEstimationFigures(const std::string& dir_name, const model::Network& net,
                                                const EstimationStudy& study) {
  namespace fs = std::filesystem;
  const fs::path dir(dir_name);
  std::vector<std::string> files;
  const int N = net.num_sections, K = static_cast<int>(study.truth.cols()) - 1;
  const std::string gnuplot = FindOnPath("gnuplot");
  auto run = [&](const std::string& script) {
    if (gnuplot.empty()) return;
    const std::string cmd = fmt::format("cd '{}' && '{}' '{}' > /dev/null 2>&1", dir.string(), gnuplot, script);
    if (std::system(cmd.c_str()) == 0) {
      const std::string png = script.substr(0, script.size() - 3) + ".png";
      if (fs::exists(dir / png)) files.push_back(png);
    }
  };
  // Error time-space diagrams: e = truth - estimate [veh/m], sections by time (every
  // 10th step when K > 2000, to keep the files small).
  const int stride = K > 2000 ? 10 : 1;
  for (const auto& r : study.results) {
    std::string csv = "# time_s section error_veh_per_m (truth - estimate)\n";
    for (int k = 0; k <= K; k += stride) {
      for (int i = 0; i < N; ++i)
        csv += fmt::format("{} {} {:.6g}\n", k * net.time_step, i + 1, study.truth(i, k) - r.estimates(i, k));
      csv += "\n";
    }
    const std::string data = "error_" + r.key + ".dat", script = "error_" + r.key + ".gp";
    model::WriteFileAtomically(dir / data, csv);
    model::WriteFileAtomically(
        dir / script,
        fmt::format("set terminal pngcairo size 900,500 noenhanced\nset output 'error_{}.png'\n"
                    "set title 'estimation error (truth - estimate) [veh/m], {}: {}'\n"
                    "set xlabel 'time [s]'\nset ylabel 'section'\nset cblabel 'veh/m'\n"
                    "set palette defined (-1 'blue', 0 'white', 1 'red')\nset cbrange [-0.05:0.05]\n"
                    "set view map\nplot '{}' using 1:2:3 with image notitle\n",
                    r.key, study.scenario_name, r.name, data));
    files.push_back(data);
    files.push_back(script);
    run(script);
  }
  // Bar chart of the table.
  std::string bars = "# estimator rmse free congested\n";
  for (const auto& r : study.results)
    bars += fmt::format("\"{}\" {:.6g} {:.6g} {:.6g}\n", r.name, r.metrics.rmse, r.metrics.free_rmse,
                        r.metrics.congested_rmse);
  model::WriteFileAtomically(dir / "estimators.dat", bars);
  model::WriteFileAtomically(
      dir / "estimators.gp",
      fmt::format("set terminal pngcairo size 1000,500 noenhanced\nset output 'estimators.png'\nset logscale y\n"
                  "set title 'RMSE (paper definition) on {}, test seed {}'\nset style data histograms\n"
                  "set style histogram clustered gap 1\nset style fill solid 0.8 border -1\nset ylabel 'veh/m'\n"
                  "set xtics rotate by -30\nset key top left\n"
                  "plot 'estimators.dat' using 2:xtic(1) title 'all states', '' using 3 title 'free sections', "
                  "'' using 4 title 'congested sections'\n",
                  study.scenario_name, study.test_seed));
  files.push_back("estimators.dat");
  files.push_back("estimators.gp");
  run("estimators.gp");
  return files;
}

}  // namespace rampart::verify
