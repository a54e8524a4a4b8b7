// SDP backends for the observer design: our own interior-point solver ("rampart")
// and the external CSDP program ("csdp", for cross-checks), behind one interface.
#pragma once

#include <memory>
#include <string>

#include "rampart/sdp/problem.h"
#include "rampart/sdp/solver.h"

namespace rampart::design {

struct BackendOptions {
  std::string name = "rampart";        ///< "rampart" or "csdp"
  sdp::SolverOptions solver;           ///< used by "rampart"
  std::string csdp_path = "/usr/bin/csdp";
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
