// SDP backends for the observer design: our own interior-point solver ("rampart")
// and the external CSDP program ("csdp", for cross-checks), behind one interface.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/solver.h"

namespace rampart::design {

/// A diagonal rescaling of an SDP that keeps its solutions (docs/lmi-derivations.md,
/// "Conditioning"): x_i = d_i x~_i, a congruence by the diagonal D_b in each block and
/// the objective divided by sigma,
///   F~_i = d_i D F_i D (i >= 1),  F~_0 = D F_0 D,  c~_i = d_i c_i / sigma,
/// so X~ = D X D and the dual is Y = sigma D Y~ D (a ray maps to a ray). Positive
/// semidefiniteness, feasibility, infeasibility and the optimal point are unchanged.
struct Equilibration {
  Eigen::VectorXd variable_scale;            ///< d (size m), > 0
  std::vector<Eigen::VectorXd> block_scale;  ///< D_b diagonals, > 0
  double objective_scale = 1.0;              ///< sigma > 0
  /// The rescaled problem.
  sdp::Problem Apply(const sdp::Problem& problem) const;
  /// Maps a solution of the rescaled problem back to the original coordinates.
  void Unscale(sdp::Solution* solution) const;
};

/// Symmetric Ruiz equilibration: `iterations` sweeps that divide every variable by the
/// largest |entry| of its F_i and every row r of a block by the square root of the
/// largest |entry| in that row over the F_i (i >= 1), so that after convergence every
/// column and every row of the data has its largest entry near 1; then sigma =
/// max |c~|. Empty rows (a row no F_i touches) keep scale 1. Scales are powers of two,
/// so applying them is exact in floating point.
Equilibration ComputeEquilibration(const sdp::Problem& problem, int iterations = 8);

/// The options the design gives our solver: its defaults, except that a phase-1 ray is
/// accepted when ||(tr(F_i Y))_i||_2 <= 1e-7 with tr(F_0 Y) = 1 (default 1e-8). Thin
/// infeasibility (alpha -> 0 on a region with a witness) gives rays with residuals near
/// 2e-8; every ray is checked again on its own by CheckInfeasibilityRay (max-norm, 1e-6)
/// in the original, unequilibrated coordinates before the design calls it infeasible.
sdp::SolverOptions DesignSolverOptions();

struct BackendOptions {
  std::string name = "rampart";        ///< "rampart" or "csdp"
  sdp::SolverOptions solver = DesignSolverOptions();  ///< used by "rampart"
  std::string csdp_path = "/usr/bin/csdp";
  /// Equilibrate (ComputeEquilibration) before every solve and map the solution back;
  /// both backends then solve the same rescaled problem.
  bool equilibrate = true;
  bool IsValid(std::string* error) const;
};

/// An SDP solver for the SDPA standard form of rampart::sdp::Problem. Results come back
/// in our conventions: x (the free variables), X = sum F_i x_i - F_0, Y (dual); for
/// kPrimalInfeasible Y is the ray with tr(F_i Y) = 0, tr(F_0 Y) > 0.
class SdpBackend {
 public:
  virtual ~SdpBackend() = default;
  virtual std::string name() const = 0;
  /// Never throws on a numerical outcome; throws std::runtime_error when the backend
  /// cannot run at all (csdp missing, unreadable output).
  virtual sdp::SolverSummary Solve(const sdp::Problem& problem, sdp::Solution* solution) = 0;

  /// Throws std::invalid_argument for an unknown name or invalid options.
  static std::unique_ptr<SdpBackend> Create(const BackendOptions& options);
};

/// True when the csdp executable exists and runs.
bool CsdpAvailable(const std::string& csdp_path = "/usr/bin/csdp");

/// Maps CSDP's return code (its manual, section "return codes") to our status, noting
/// that CSDP's primal is our dual: CSDP "dual infeasible" (2) is our kPrimalInfeasible.
sdp::SolverStatus StatusFromCsdpCode(int code);

/// Reads a CSDP solution file: the first line is y (our x), then "matno blk i j value"
/// with matno 1 = CSDP's Z (our X) and 2 = CSDP's X (our Y). Throws std::runtime_error.
void ReadCsdpSolution(const std::string& path, const sdp::Problem& problem, sdp::Solution* solution);

/// Checks a primal-infeasibility ray Y on its own: Y >= 0 up to rounding, the ratios
/// |tr(F_i Y)| / tr(F_0 Y) small. Returns the worst ratio max_i |tr(F_i Y)| * scale_i /
/// tr(F_0 Y) (scale_i = 1) and the most negative eigenvalue relative to the largest.
struct RayCheck {
  double f0_trace = 0.0;            ///< tr(F_0 Y) (> 0 for a certificate)
  double max_constraint_residual = 0.0;  ///< max_i |tr(F_i Y)| / tr(F_0 Y)
  double min_eigenvalue_ratio = 0.0;     ///< lambda_min(Y) / lambda_max(Y)
  bool holds = false;               ///< all three within tolerance (1e-6)
  std::string Report() const;
};
RayCheck CheckInfeasibilityRay(const sdp::Problem& problem, const sdp::BlockMatrix& y,
                               double tolerance = 1e-6);

}  // namespace rampart::design
