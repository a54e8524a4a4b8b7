// Measurement replay (`rampart estimate`): the observer and the UKF run on
// time-stamped measurements from a file instead of a simulation (docs/file-formats.md,
// "Measurement CSV"; docs/sumo.md).
//
// Observer (paper section III, docs/paper-notes.md section 2), with a per-step sensor mask:
//   xhat[k+1] = F(xhat[k], u[k]) + sum_{i valid at k} L_i (y_i[k] - C_i xhat[k]),
// i.e. the column L_i of a sensor whose reading is missing, NaN, out of [0, rho_m] or
// flagged bad is not applied at that step. F is the ACTM (A x + f(x, u), whatever A
// the design used, is the same F).
// UKF (paper section IV.B, rampart/verify/ukf.h): the measurement update at step k uses
// only the valid rows of C and R (a filter on the valid rows takes the state and
// covariance, corrects, and hands them back); with no valid reading there is no update.
// Both report the one-step prediction xhat[k] (from readings up to k - 1), the same
// information for both; xhat[0] is the initial estimate.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"
#include "rampart/model/gain_schedule.h"
#include "rampart/model/profiles.h"
#include "rampart/model/scenario.h"
#include "rampart/model/sensors.h"
#include "rampart/verify/projection.h"
#include "rampart/verify/ukf.h"

namespace rampart::verify {

/// Why a reading was not used.
enum class SkipReason : std::uint8_t {
  kUsed = 0,
  kMissingValue,   ///< empty cell or NaN
  kMissingColumn,  ///< the sensor has no column in the file
  kOutOfRange,     ///< outside [0, rho_m] of the measured cell (after unit conversion)
  kFlagged,        ///< the file's flag column marks it bad
  kNoRow,          ///< the file has no row for that step
};
std::string ToString(SkipReason reason);
constexpr int kNumSkipReasons = 6;

/// Time-stamped measurements on the scenario's step grid.
struct MeasurementSeries {
  int last_step = 0;             ///< K: readings cover steps 0..K
  Eigen::MatrixXd y;             ///< p x (K + 1) densities [veh/m]; NaN where not used
  /// reason(i, k): why y(i, k) is NaN (kUsed where it is a number).
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic> reason;
  std::vector<std::string> columns;  ///< the file column of each sensor ("" when missing)
  std::vector<std::string> units;    ///< the unit of each sensor column as declared
  /// Occupancy readings above the standing-queue density, capped to it (per sensor).
  std::vector<std::int64_t> saturated;
  std::vector<std::string> warnings;

  /// Count of each reason per sensor: counts[i][r].
  std::vector<std::vector<std::int64_t>> Counts() const;
};

struct MeasurementReadOptions {
  /// Occupancy to density: rho = lanes * occupancy / (100 L_eff) [m], at most
  /// lanes / jam_spacing_m (model::LoopDensity: a vehicle standing on the loop).
  double effective_vehicle_length_m = 5.0;
  double jam_spacing_m = 7.5;  ///< at least L_eff
  /// Skip readings outside [0, rho_m] of the measured cell (kOutOfRange). Off: keep them
  /// (for simulated data whose Gaussian noise makes small densities negative).
  bool range_check = true;
  bool IsValid(std::string* error) const;
};

/// Reads a measurement CSV (docs/file-formats.md, "Measurement CSV"): a `time_s` (or
/// `step`) column on the grid k T, strictly increasing; one column per sensor named
/// as `rampart simulate` writes it ("y2_section_5") or by its cell ("section_5",
/// "on_ramp_2", "off_ramp_1"); optional "<column>_flag" columns (non-zero = bad);
/// units in a "# units: column=unit" comment: veh/m (default), veh/km, or % / percent
/// (occupancy, converted with the lane count and L_eff). Throws rampart::InputError
/// naming the file and the line for a time stamp out of order or off the grid, a
/// column that is no sensor of the scenario, an unknown unit, or a non-number.
MeasurementSeries ReadMeasurementCsv(const std::string& path, const model::Network& network,
                                     const model::SensorLayout& layout,
                                     const MeasurementReadOptions& options);

/// Reads inputs for steps 0..steps-1 from a CSV with the columns of an input profile
/// (f_in, f_out, fhat_j, fcheck_l, optional beta_l, xi_j; see model/profiles.h) and an
/// optional "# units:" comment giving flows in veh/s (default) or veh/h. Missing beta_l
/// and xi_j take `beta` / `xi`. Throws rampart::InputError naming the file, line, column.
model::InputProfile ReadInputCsvWithUnits(const std::string& path, const model::Network& network,
                                          int steps, const Eigen::VectorXd& beta,
                                          const Eigen::VectorXd& xi);

/// A run of an estimator over steps 0..K.
struct ReplayRun {
  Eigen::MatrixXd estimates;   ///< n x (K + 1), column k = xhat[k]
  std::int64_t corrections = 0;  ///< sensor readings applied
  std::int64_t skipped = 0;      ///< sensor readings not applied (NaN)
  double seconds = 0.0;
  /// Observer with a gain schedule: correction steps at which a class's gain or a fitted row, not L0, was applied.
  std::int64_t scheduled_steps = 0;
  UnscentedKalmanFilter::Summary ukf;  ///< UKF only: counters summed over the run
};

/// The observer with gain L (n x p) and sensors `sensor_states` (size p, C = unit rows)
/// over inputs u[0..K-1] and readings y (p x (K + 1), NaN = skip). With `projector`,
/// every estimate is projected (PNormBoxProjector::Project) after its step. With
/// `selector` (a gain file's schedule, model/gain_schedule.h) the gain of step k is
/// selector->Select(xhat[k]) instead of L. Throws std::invalid_argument on sizes.
ReplayRun ReplayObserver(const model::ActmModel& model, const Eigen::Ref<const Eigen::MatrixXd>& L,
                         const std::vector<int>& sensor_states, const model::InputProfile& inputs,
                         const Eigen::Ref<const Eigen::MatrixXd>& y,
                         const Eigen::Ref<const Eigen::VectorXd>& xhat0,
                         PNormBoxProjector* projector = nullptr,
                         const model::GainSelector* selector = nullptr);

/// The UKF with the same conventions (C from `sensor_states`).
ReplayRun ReplayUkf(const model::ActmModel& model, const UnscentedKalmanFilter::Options& options,
                    const std::vector<int>& sensor_states, const model::InputProfile& inputs,
                    const Eigen::Ref<const Eigen::MatrixXd>& y,
                    const Eigen::Ref<const Eigen::VectorXd>& x0);

/// Errors against a ground truth (rows of `truth` = states, K + 1 columns): the paper's
/// RMSE (sum over states of per-state RMS over k = 1..K) and per-state RMS.
struct ErrorReport {
  double paper_rmse = 0.0;
  Eigen::VectorXd per_state_rms;
  double sections_rmse = 0.0;  ///< the paper's sum restricted to the sections
};
ErrorReport CompareWithTruth(const Eigen::Ref<const Eigen::MatrixXd>& estimates,
                             const Eigen::Ref<const Eigen::MatrixXd>& truth, int num_sections);

/// Reads a states CSV (the format of `rampart simulate` states.csv or `rampart sumo
/// convert`): columns rho_i, rhohat_j, rhocheck_l; returns n x rows. Every value must be a
/// finite number (rampart::InputError naming the file, line and column otherwise).
Eigen::MatrixXd ReadStatesCsv(const std::string& path, const model::Network& network);

/// The summary.json of `rampart estimate`.
std::string ReplaySummaryJson(const model::Scenario& scenario, const MeasurementSeries& m,
                              const std::string& measurements_path, const ReplayRun* observer,
                              const ReplayRun* ukf, const ErrorReport* observer_error,
                              const ErrorReport* ukf_error);

}  // namespace rampart::verify
