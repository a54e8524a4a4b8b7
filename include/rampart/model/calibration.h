// Fundamental-diagram calibration: a least-squares fit of the triangular diagram
// (paper eq. triangular_model) to flow-density samples from detectors or edges
// (docs/sumo.md, "Calibration").
//
// Model, per lane, with densities in veh/m and flows in veh/s:
//   q(rho) = min( v_f rho, w_c (rho_m - rho) ),   rho_c = w_c rho_m / (v_f + w_c).
// Written with the breakpoint rho_c as the only nonlinear parameter,
//   q(rho) = v_f min(rho, rho_c) - w_c max(rho - rho_c, 0),
// which is continuous at rho_c and *linear* in (v_f, w_c) once rho_c is fixed. The
// fit minimises the sum of squared flow residuals
//   S(rho_c) = min_{v_f, w_c} sum_k (q_k - q(rho_k))^2
// by a scan of rho_c over the sample densities followed by a golden-section
// refinement inside the best bracket, solving a 2 x 2 normal system per candidate
// (prefix sums over the density-sorted samples make each candidate O(1)).
// Then rho_m = rho_c (v_f + w_c) / w_c. The slope v_f is set by the free-flow
// samples and w_c by the congested ones; they share only the capacity v_f rho_c,
// so congestion scatter (where SUMO's car following is far from triangular) moves
// the breakpoint and the capacity, not the free-flow slope.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"

namespace rampart::model {

/// Least-squares fit of a triangular fundamental diagram.
class TriangularDiagramFit {
 public:
  struct Options {
    /// Each branch needs at least this many samples (free: rho <= rho_c, congested: rho > rho_c).
    int min_samples_per_branch = 3;
    /// Golden-section iterations refining rho_c inside the best scan bracket.
    int refinement_iterations = 60;
    /// Samples with a density above this are dropped before fitting [veh/m] (<= 0: keep all).
    double max_density = 0.0;

    /// False with a message naming the field when a value is impossible.
    bool IsValid(std::string* error) const;
  };

  enum class Status {
    kSuccess,             ///< both branches fitted with v_f > 0, w_c > 0
    kInsufficientData,    ///< fewer than 2 min_samples_per_branch finite samples
    kNoCongestedBranch,   ///< no breakpoint gives w_c > 0: the data never leaves free flow
  };

  struct Summary {
    Status status = Status::kInsufficientData;
    std::string message = "Fit was not called.";
    FundamentalDiagram diagram;       ///< v_f, w_c, rho_c, rho_m of the fit (per lane)
    int num_samples = 0;              ///< finite samples used
    int num_dropped = 0;              ///< non-finite or above max_density
    int num_free = 0;                 ///< samples with rho <= rho_c
    int num_congested = 0;            ///< samples with rho > rho_c
    Eigen::VectorXd residuals;        ///< q_k - q(rho_k) of every used sample [veh/s]
    double rms_residual = 0.0;        ///< sqrt(mean residual^2) [veh/s]
    double rms_residual_free = 0.0;   ///< over the free-flow samples [veh/s]
    double rms_residual_congested = 0.0;  ///< over the congested samples [veh/s]
    double r_squared = 0.0;           ///< 1 - SSE / total sum of squares of the flows
    double max_flow_observed = 0.0;   ///< [veh/s]

    [[nodiscard]] bool is_success() const { return status == Status::kSuccess; }
    std::string BriefReport() const;
    std::string FullReport() const;
  };

  /// Fits the diagram to samples (density [veh/m], flow [veh/s]) of equal size. Samples
  /// that are not finite are dropped and counted. Throws std::invalid_argument when the
  /// sizes differ or the options are invalid; a fit that cannot be made is a status.
  static Summary Fit(const Eigen::Ref<const Eigen::VectorXd>& density,
                     const Eigen::Ref<const Eigen::VectorXd>& flow, const Options& options);
};

std::string ToString(TriangularDiagramFit::Status status);

/// q(rho) = min(v_f rho, w_c (rho_m - rho)) of a diagram [veh/s], clipped below at 0.
double TriangularFlow(const FundamentalDiagram& fd, double density);

/// Flow-density samples read from a CSV file: columns `density_*` and `flow_*` whose
/// suffix states the unit (docs/file-formats.md, "Flow-density samples"):
///   density_veh_per_m, density_veh_per_km; flow_veh_per_s, flow_veh_per_h.
/// Values are converted to veh/m and veh/s and divided by `lanes` (per-lane samples).
/// Empty or "nan" cells give NaN (dropped by the fit). Throws rampart::InputError naming
/// the file, the row and the column.
struct FlowDensitySamples {
  Eigen::VectorXd density;  ///< [veh/m per lane]
  Eigen::VectorXd flow;     ///< [veh/s per lane]
};
FlowDensitySamples ReadFlowDensityCsv(const std::string& path, double lanes = 1.0);

/// Writes DIR/fit.json, DIR/samples.dat, DIR/fit.gp and, when gnuplot is on the PATH,
/// renders DIR/fit.png (scatter of the samples with the fitted diagram). Returns false
/// when gnuplot is missing or failed (the other files are written anyway).
bool WriteCalibrationFiles(const std::string& dir, const Eigen::Ref<const Eigen::VectorXd>& density,
                           const Eigen::Ref<const Eigen::VectorXd>& flow,
                           const TriangularDiagramFit::Summary& summary, const std::string& title,
                           std::string* gnuplot_message);

/// fit.json text of a summary.
std::string CalibrationJson(const TriangularDiagramFit::Summary& summary);

}  // namespace rampart::model
