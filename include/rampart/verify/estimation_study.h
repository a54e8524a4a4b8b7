// The observer against the estimators engineers run, on the same causal readings and
// the same inputs, trained and tested on different seeds (docs/verification.md,
// "Estimation study"; docs/case-study.md, "Estimation under an honest protocol").
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/gain_file.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/scenario.h"
#include "rampart/verify/baselines.h"
#include "rampart/verify/ukf.h"

namespace rampart::verify {

/// Errors e[k] = x[k] - xhat[k] over k = 1..K. Cells of the time-space plane are the
/// (section, step) pairs; a cell is congested when the true density is above the
/// section's critical density.
struct EstimationMetrics {
  double rmse = 0.0;           ///< the paper's: sum over all n states of the RMS over k = 1..K
  double sections_rmse = 0.0;  ///< the same sum over the N sections
  /// sum over sections i of sqrt((1/K) sum_{k: cell (i, k) free} e_i[k]^2), and the
  /// congested counterpart: per section free^2 + congested^2 = rms_i^2.
  double free_rmse = 0.0, congested_rmse = 0.0;
  double mae = 0.0;                          ///< mean |e| over all states and k = 1..K
  double free_mae = 0.0, congested_mae = 0.0;  ///< mean |e| over free / congested section cells
  long long free_cells = 0, congested_cells = 0;
  Eigen::VectorXd per_state_rms;  ///< size n
  Eigen::VectorXd per_section_free_rms, per_section_congested_rms;  ///< size N
};
EstimationMetrics ComputeMetrics(const model::Network& network, const Eigen::Ref<const Eigen::MatrixXd>& truth,
                                 const Eigen::Ref<const Eigen::MatrixXd>& estimates);

struct EstimatorResult {
  std::string key;       ///< observer, open_loop, interpolation, hold_upstream, asm, ukf_paper, ukf_tuned, enkf
  std::string name;      ///< for tables
  std::string settings;  ///< one line: the parameters it ran with
  Eigen::MatrixXd estimates{};
  EstimationMetrics metrics{};
  double seconds = 0.0;
  double microseconds_per_step = 0.0;
};

/// The UKF tuning on R training runs: every (Q = q I, R = r I) of the grid, standard sigma
/// points (alpha = 1, beta = 2, kappa = 0), scored by the paper's RMSE on each run; the
/// point of least mean RMSE over the runs is chosen (docs/verification.md, "Baselines"). The
/// mean is the one of verify/observer_tuning.h; the UKF's grid has no preferred point, so
/// the one-standard-error tie-break of the observer's rule does not apply.
struct TuningRecord {
  std::vector<double> q, r;                     ///< the grid points, q-major
  std::vector<double> training_rmse;            ///< per point: the mean over the runs
  std::vector<std::vector<double>> run_rmse;    ///< per point, per run (run order of `runs`)
  std::vector<std::string> runs;                ///< the training runs' names
  double best_q = 0.0, best_r = 0.0, best_training_rmse = 0.0;

  [[nodiscard]] bool is_tuned() const { return !q.empty(); }
  /// "grid search on 2 training runs (r42, r44)".
  std::string Source() const;
  /// The grid's scores, one line per point (per run and the mean), the chosen one marked.
  std::string Table() const;
  /// JSON object: `source`, `runs`, `rule`, `q`, `r`, `training_rmse` (mean per point),
  /// `training_rmse_per_run`, `best_q`, `best_r`, `best_training_rmse`.
  std::string ToJson() const;
};

struct EstimationStudyOptions {
  /// The seed paper's setting (estimators given the true inputs, no disturbance, every
  /// sensor every step, sensors.noise_variance) instead of the scenario's protocol.
  bool paper_setting = false;
  /// The observer's estimate projected onto [0, rho_m] in its certificate's P-norm.
  bool projection = false;
  /// xhat[0] for every estimator: initial_density_fraction * rho_c unless given.
  Eigen::VectorXd initial_estimate;
  double initial_density_fraction = 0.5;
  std::vector<double> ukf_q_grid = {1e-7, 1e-6, 1e-5, 1e-4};
  std::vector<double> ukf_r_grid = {1e-6, 1e-5, 1e-4};
  UnscentedKalmanFilter::Options paper_ukf;  ///< the paper's settings (defaults)
  /// The EnKF; its Q and R are replaced by the tuned UKF's unless keep_enkf_noise.
  EnsembleKalmanOptions enkf;
  bool keep_enkf_noise = false;
  AdaptiveSmoothingOptions adaptive_smoothing;
  /// Keys of the estimators to run (EstimatorResult::key); empty runs all.
  std::vector<std::string> estimators;
  bool IsValid(int num_states, std::string* error) const;
  bool Wants(const std::string& key) const;
};

struct EstimationStudy {
  std::string scenario_name;
  std::string protocol;  ///< "paper reproduction" or a one-line description of the protocol
  std::uint64_t training_seed = 0, test_seed = 0;
  int steps = 0, num_states = 0, num_sensors = 0;
  std::vector<int> sensor_periods_steps;
  double max_disturbance = 0.0;
  TuningRecord tuning;
  std::vector<EstimatorResult> results;
  std::string gains_formulation, gains_region;
  Eigen::MatrixXd truth;  ///< n x (K + 1), the test run's states

  const EstimatorResult* Find(const std::string& key) const;
  /// The table: per estimator RMSE, sections split free / congested, MAE, us per step.
  std::string Table() const;
  /// Whether the observer meets each target (docs/case-study.md), with the figures.
  std::string Targets() const;
  std::string BriefReport() const;
  std::string FullReport() const;
  std::string ToJson() const;
};

/// One run's data as the estimators see it: `inputs` (what they know), causal `readings`
/// (p x (K + 1)), `truth` (n x (K + 1)) for the metrics, and the initial estimate `x0`.
/// It refers to its data, which must outlive it (build it in the call).
struct EstimatorData {
  const model::InputProfile& inputs;
  Eigen::Ref<const Eigen::MatrixXd> readings;
  Eigen::Ref<const Eigen::MatrixXd> truth;
  Eigen::Ref<const Eigen::VectorXd> x0;
};

/// Every estimator on one run's `data` with the sensor geometry. `gains` may be null (no
/// observer). `tuning` chooses the tuned UKF's Q and R (and the EnKF's); null (or a record
/// that is not tuned) means they use options.enkf's variances, and the row is labelled
/// "UKF, Q and R given", not tuned.
std::vector<EstimatorResult> RunEstimators(const model::ActmModel& model, const SensorGeometry& geometry,
                                           const EstimatorData& data, const model::GainFile* gains,
                                           const EstimationStudyOptions& options, const TuningRecord* tuning,
                                           std::ostream* progress);

/// One training run, owning its data: what the estimators see and the truth they are
/// scored against (`rampart tune-observer --training`, `rampart estimate --training`).
struct TrainingRun {
  std::string name;  ///< for records: the directory or "seed S"
  model::InputProfile inputs;
  Eigen::MatrixXd readings, truth;  ///< p x (K + 1), n x (K + 1)
  Eigen::VectorXd x0;
  SensorGeometry geometry;
  EstimatorData Data() const { return {inputs, readings, truth, x0}; }
};

/// Grid search of the UKF's (q, r) (options.ukf_q_grid x ukf_r_grid) on the training runs:
/// the paper's RMSE against each run's truth, the least mean over the runs chosen
/// (TuningRecord). Throws std::invalid_argument when `runs` is empty.
TuningRecord TuneUkf(const model::ActmModel& model, const std::vector<TrainingRun>& runs,
                     const EstimationStudyOptions& options, std::ostream* progress);
/// The same on one run given by reference (`name` for the record).
TuningRecord TuneUkf(const model::ActmModel& model, const SensorGeometry& geometry, const EstimatorData& data,
                     const EstimationStudyOptions& options, std::ostream* progress,
                     const std::string& name = "the training run");

/// The geometry of a scenario's sensors under its protocol (reading lags from periods).
SensorGeometry GeometryOf(const model::Scenario& scenario, const model::SensorSchedule& schedule, bool instant);

/// Training run (tuning) with the protocol's training seed, test run with the
/// scenario's seed, every estimator on the test run. Throws rampart::InputError when
/// the two seeds are equal or the gain file does not fit the scenario.
EstimationStudy RunEstimationStudy(const model::Scenario& scenario, const model::GainFile* gains,
                                   const EstimationStudyOptions& options, std::ostream* progress = nullptr);

/// The study's figures: per estimator the error time-space diagram of the sections
/// (CSV + gnuplot script) and one bar chart of the table; PNGs when gnuplot is found.
/// Returns the file names written into `dir` (an existing folder).
std::vector<std::string> WriteEstimationFigures(const std::string& dir, const model::Network& network,
                                                const EstimationStudy& study);

}  // namespace rampart::verify
