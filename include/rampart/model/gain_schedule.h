// A gain scheduled on the estimate's traffic regime (docs/file-formats.md, "gain file",
// `schedule`; docs/decisions.md, "A gain scheduled on the regime"; docs/lmi-derivations.md,
// "What a scheduled gain file certifies").
//
// The gain file's certified gain L0 stays the gain on its region; a schedule adds gains
// for regime classes. A class is a set of congested sections: section i is congested in
// the estimate xhat when xhat_i is above its key threshold
//   t_i = u_i + f (rho_m,i - u_i),   u = the certified region's upper bound (rho_c for the
// region 'uncongested'), f in [0, 1) the file's key_threshold_fraction.
// At every step
//   key(xhat) = { i in 1..N : xhat_i > t_i },
//   L[k] = L0                                  when key(xhat[k]) is empty,
//        = L_c, c the designed class nearest to key(xhat[k]) in Hamming distance
//          (ties: the first in file order)     otherwise, L0 when no class is designed.
// Each class's gain is the steady-state Kalman gain of its stored linearisation J_c
// (n x n) corrected every H steps (SteadyStateKalmanGain), in every row or only in the rows
// of the queue's tail (kalman_rows_margin), L0's elsewhere; check-gains derives it again.
//
// The fitted form (`row_gains` instead of `classes`; docs/decisions.md, "Gain rows fitted
// to the training runs") schedules each row of a section on the estimate's local regime:
//   pattern_i(xhat) = sum_{j = 0..2r} 2^j [section i - r + j exists and xhat of it > t],
//   row i of L[k] = l_(i, pattern_i(xhat[k]))  when the file has that (row, pattern),
//                 = row i of L0                 otherwise (always for pattern 0),
// r the neighbourhood radius; ramp rows are L0's. The rows are fitted to training runs
// (verify/fitted_gain_design.h), which the file does not hold.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rampart::model {

struct GainSchedule {
  /// One fitted row of the fitted form: section `section`'s row of L when its local
  /// pattern is `pattern`.
  struct RowGain {
    int section = 0;                      ///< 1-based: the row of L
    int pattern = 0;                      ///< 1 .. 2^(2r+1) - 1: bit j = section - r + j congested
    std::int64_t training_steps = 0;      ///< correction steps of the training runs it was fitted on
    Eigen::RowVectorXd l;                 ///< 1 x p
  };
  struct Class {
    std::vector<int> congested_sections;  ///< 1-based, increasing, nonempty
    std::int64_t training_steps = 0;      ///< steps of the training truth in this class
    Eigen::MatrixXd jacobian;             ///< n x n: mean dF/dx over those steps (central differences)
    Eigen::MatrixXd L;                    ///< n x p: ScheduledClassGain(...)
  };
  int num_sections = 0;                   ///< N: the sections the key is taken over
  double process_noise_variance = 0.0;    ///< q [(veh/m)^2 per step]: Q = q I
  double measurement_noise_variance = 0.0;  ///< r [(veh/m)^2]: R = r I
  int correction_interval_steps = 1;      ///< H: readings arrive every H steps
  /// Which rows of a class's gain are the Kalman gain's: -1 every row; m >= 0 the rows of
  /// the queue's tail, the sections from m upstream to m downstream of the class's most
  /// upstream congested section; the other rows are L0's (ScheduledClassGain).
  int kalman_rows_margin = -1;
  /// f of the header: 0 keys on the region's bound itself; above 0 a section counts as
  /// congested only that far into the congested branch (densities near rho_c flicker).
  double key_threshold_fraction = 0.0;
  Eigen::VectorXd key_thresholds;         ///< t, size N [veh/m]
  std::string procedure;                  ///< one line: how the classes were designed
  std::vector<std::string> training_runs; ///< the runs the linearisations came from
  std::vector<Class> classes;             ///< the first is the most frequent in training
  /// The fitted form: r of the header (0..2), and its rows (increasing (section, pattern));
  /// a schedule has classes or row gains, not both.
  int neighbourhood_radius = 1;
  double regularisation = 0.0;            ///< lambda of the fit [(veh/m)^2], a record
  int fit_iterations = 0;                 ///< observer re-runs of the fit, a record
  std::vector<RowGain> row_gains;

  [[nodiscard]] bool present() const { return !classes.empty() || !row_gains.empty(); }
  [[nodiscard]] bool fitted() const { return !row_gains.empty(); }
};

/// The steady-state gain of the Kalman filter for x+ = J x + w, y = C x + v, Q = q I,
/// R = r I, with readings every H steps (the lifted pair Phi = J^H,
/// Q_H = q sum_{i < H} J^i J^i'): P solves the Riccati equation
///   P = Phi (P - P C' (C P C' + R)^-1 C P) Phi' + Q_H
/// by fixed-point iteration from P = Q_H, and the predictor gain is L = J P C' (C P C' + R)^-1
/// (the correction at a reading's step, then the model step). Returns false (L untouched)
/// when the iteration does not settle (relative change of L above 1e-10 after 20000
/// iterations) or produces a non-finite number: the pair has no such gain.
bool SteadyStateKalmanGain(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::MatrixXd>& C,
                           double q, double r, int H, Eigen::MatrixXd* L);

/// A class's gain: the rows of SteadyStateKalmanGain(c.jacobian, C, q, r, H) that
/// schedule.kalman_rows_margin selects, L0's rows elsewhere. False when the Kalman gain
/// does not exist (see SteadyStateKalmanGain).
bool ScheduledClassGain(const GainSchedule& schedule, const GainSchedule::Class& c, const Eigen::MatrixXd& L0,
                        const Eigen::MatrixXd& C, Eigen::MatrixXd* L);

/// The local pattern of section `section` (1-based) in a key (bit i - 1: section i
/// congested) over `sections` sections, radius r: bit j = section - r + j congested.
int LocalPattern(std::uint64_t key, int section, int radius, int sections);

/// The run-time choice of the header: a lookup and the gain's reference. Holds references
/// to the gain file's L0 and schedule, which must outlive it. No allocation in Select once
/// the workspace has L0's size. Select is const and keeps no state: one selector may serve
/// several threads, each with its own workspace.
class GainSelector {
 public:
  /// The keys of `schedule.key_thresholds`; `upper` (the certified region's upper bound)
  /// stands in for thresholds the schedule does not have (size >= schedule.num_sections).
  GainSelector(const Eigen::MatrixXd& L0, const Eigen::VectorXd& upper, const GainSchedule& schedule);
  /// The gain for estimate `xhat`. The class form returns L0 or a class's gain; the fitted
  /// form composes its rows into `*workspace` (n x p) and returns it, or returns L0 when
  /// every row is L0's. `chosen` receives -1 for L0, else the class index (the fitted form:
  /// the number of fitted rows used minus 1). Throws std::invalid_argument when the fitted
  /// form is given no workspace.
  const Eigen::MatrixXd& Select(const Eigen::Ref<const Eigen::VectorXd>& xhat, Eigen::MatrixXd* workspace,
                                int* chosen = nullptr) const;
  int num_classes() const { return static_cast<int>(keys_.size()); }

 private:
  const Eigen::MatrixXd& l0_;
  const GainSchedule& schedule_;
  Eigen::VectorXd thresholds_;        ///< N
  std::vector<std::uint64_t> keys_;   ///< bit i - 1 set: section i congested
  /// The fitted form: row_index_[(section - 1) * 2^(2r+1) + pattern] = the index into
  /// schedule.row_gains, -1 for L0's row.
  std::vector<int> row_index_;
};

/// t of the header: upper_i + f (jam_i - upper_i) for the first `sections` entries.
Eigen::VectorXd ScheduleKeyThresholds(const Eigen::VectorXd& upper, const Eigen::VectorXd& jam, double fraction,
                                      int sections);

/// The key of a class (bit i - 1 for section i). Sections must be in 1..64.
std::uint64_t ScheduleKey(const std::vector<int>& congested_sections);

}  // namespace rampart::model
