// Observer design: from the model, a sensor layout and a region to Theorem 1's data,
// one certified solve, and the gain file's numbers (docs/lmi-derivations.md).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/design/gain_file.h"
#include "rampart/design/noise_weights.h"
#include "rampart/design/sdp_backend.h"
#include "rampart/design/theorem_one.h"
#include "rampart/model/actm.h"

namespace rampart::design {

/// How A is chosen (docs/lmi-derivations.md, "A != I").
struct LinearPartOptions {
  std::string source = "identity";  ///< "identity", "regime:NAME" (NAME = uncongested), or a matrix file
  /// When not empty: A itself (n x n), and `source` only names it (no file is read).
  Eigen::MatrixXd matrix;
};

/// Everything that turns (model, inputs, layout, region) into an ObserverProblem.
struct ProblemOptions {
  LinearPartOptions a;
  /// Z = z_scale * I_n (the paper's 0.1 I).
  double z_scale = 0.1;
  /// gamma < 0: compute the certified upper bound on the region from the Jacobian enclosure.
  double gamma = -1.0;
  /// Samples of the Jacobian for the lower bound on the Lipschitz constant.
  int lipschitz_samples = 2000;
  unsigned seed = 1;
  /// Structured formulation (docs/lmi-derivations.md, "Structured formulations"): P_ab = 0
  /// unless the cells of states a and b are at most this many cells apart; -1: dense P.
  int p_bandwidth_cells = -1;
  /// Gains with local support: L_ak = 0 unless state a is within this many cells of the
  /// cell sensor k measures (dilated LMI 1); -1: dense L.
  int gain_radius_cells = -1;
  /// Further step inputs (split ratios, xi) the certificate must cover besides the nominal
  /// ones, e.g. every distinct (beta, xi) of a time-varying profile: the certified gamma is
  /// then the bound on the entry-wise hull of all their Jacobian enclosures (the envelope).
  std::vector<model::StepInputs> envelope;
  /// When present: Bw and Dw weighted by a training run's model and reading errors
  /// (noise_weights.h) instead of [I, 0] and [0, I]; p must be its number of sensors.
  NoiseWeights weights;
  bool IsValid(std::string* error) const;
};

/// Diagnostics of the problem construction, for reports and gain files.
struct ProblemInfo {
  std::string a_source;
  bool gamma_certified = false;
  double gamma_upper_bound = 0.0;  ///< certified, from the enclosure of J_f - (A - I)
  double gamma_lower_bound = 0.0;  ///< sampled max |J_f(x) - (A - I)|_2 over states in the region
  int lower_bound_samples_in_region = 0;
  std::vector<std::string> warnings;
};

/// The cell (0-based section) of each state: section i is cell i, a ramp is the cell of
/// its section (size n).
std::vector<int> StateCells(const model::Network& network);
/// The free entries of a structured formulation: P within `p_bandwidth_cells` cells, the gain
/// of sensor k (row k of C) within `gain_radius_cells` cells of its measured state; -1: dense.
Sparsity MakeSparsity(const std::vector<int>& cell, const Eigen::MatrixXd& C, int p_bandwidth_cells,
                      int gain_radius_cells);

/// Sensor matrix C (p x n, unit rows) for 0-based state indices.
Eigen::MatrixXd SensorMatrix(int n, const std::vector<int>& measured_states);

/// Builds Theorem 1's data. Bw = [I_n, 0], Dw = [0, I_p] (q = n + p: a process
/// disturbance on every state and noise on every sensor), or their weighted form when
/// options.weights is present (NoiseWeights::DisturbanceMatrices), Z = z_scale I, gamma as
/// options say, the multiplier structure on the region. Throws rampart::InputError.
ObserverProblem MakeObserverProblem(const model::ActmModel& model, const model::StepInputs& inputs,
                                    const Eigen::MatrixXd& C, const model::Region& region,
                                    const ProblemOptions& options, ProblemInfo* info);

/// The branch geometry of the min graph on the region (theorem_one.h).
MultiplierStructure BuildMultiplierStructure(const model::ActmModel& model,
                                             const model::StepInputs& inputs,
                                             const model::Region& region);

/// Reads an n x n matrix from a JSON file (array of rows) or a whitespace text file.
Eigen::MatrixXd ReadMatrixFile(const std::string& path, int n);

/// Reads a user region: {"name": ..., "description": text, "base": "full" | "uncongested",
/// "lower": x or [..], "upper": ..., "allowed": [[bool per branch] per node], "allowed_kinds":
/// ["free-flow demand", ...], "nodes": {"<node name prefix>": [kinds]}} (docs/file-formats.md).
model::Region ReadRegionFile(const std::string& path, const model::ActmModel& model,
                             const model::StepInputs& inputs);
/// The region as a region file (docs/file-formats.md): name, description, the box as
/// arrays and the exact `allowed` table (node x branch); ReadRegionFile gives it back.
std::string RegionFileText(const model::Region& region, const std::string& description);
/// "full", "uncongested" or a file.
model::Region MakeRegion(const std::string& spec, const model::ActmModel& model,
                         const model::StepInputs& inputs);

enum class DesignStatus {
  kNotRun,
  kCertified,      ///< solved and the independent recheck holds
  kInfeasible,     ///< the solver reports the LMIs infeasible (ray in the summary)
  kRecheckFailed,  ///< the solver says solved, the recheck does not hold (docs/paper-notes.md section 3)
  kSolverFailed,   ///< numerical trouble, no conclusion
};
std::string ToString(DesignStatus s);

struct DesignOptions {
  Formulation formulation = Formulation::kDerived;
  double alpha = 0.05;
  double mu1 = 1e4;                     ///< only sets the scale of P in the output
  double margin_factor = 1e-6;          ///< certificate: lambda_max <= -margin_factor lambda_min(P)
  double solve_margin_factor = 1e-5;    ///< imposed in the SDP (>= margin_factor)
  BackendOptions backend;
  /// SolveFixedMu0 only: solve the compiled program at fixed mu0 as it stands (true) instead
  /// of the normalised problem rescaled to mu0 (false, the default; docs/lmi-derivations.md,
  /// "Conditioning", shows why the direct program is weakly infeasible for an infeasible alpha).
  bool fixed_mu0_direct = false;
  bool IsValid(std::string* error) const;
};

struct DesignSummary {
  DesignStatus status = DesignStatus::kNotRun;
  std::string message = "Design was not run.";
  sdp::SolverSummary solver;
  RayCheck ray;                 ///< for kInfeasible: the ray checked on its own
  Certificate certificate;      ///< for kCertified / kRecheckFailed
  double mu = 0.0;
  double seconds = 0.0;
  int lmi_size = 0;             ///< order of LMI 1
  int num_variables = 0;
  bool is_certified() const { return status == DesignStatus::kCertified; }
  std::string BriefReport() const;
  std::string FullReport() const;
};

/// Solves the normalised problem (docs/paper-notes.md section 2) at options.alpha and fills the
/// numbers of `gains` (L, P, Y, A, C, Bw, Dw, Z, alpha, mu*, gamma, epsilon or
/// multipliers, structure, certificate) in the user's scaling P = P'/mu1. `gains` is
/// filled only for kCertified. `exported` (optional) receives the compiled program.
DesignSummary SolveTheoremOne(const ObserverProblem& problem, const DesignOptions& options,
                              GainFile* gains, CompiledLmiProgram* exported = nullptr);

/// The paper's subproblem at fixed (alpha, mu0): min mu0 mu1 + mu2 over P, Y, eps (tau),
/// mu1, mu2. By default solved as the normalised problem and rescaled exactly to mu0
/// (P = t P', mu1 = 1/t, t = mu0/mu0'); the certificate is rechecked at that scale. Returns
/// mu (0 when not certified) and the status; kInfeasible carries the checked ray of the
/// normalised problem. Throws rampart::InputError for mu0 <= 0 or invalid options.
DesignSummary SolveFixedMu0(const ObserverProblem& problem, const DesignOptions& options,
                            double mu0);

/// Why a solve reached no verdict, in one line: the status, the iteration it ended at and
/// the final relative measures of the problem solved (the equilibrated one, as the design
/// solves it), then the solver's message, e.g. "InsufficientProgress at iteration 47, pinf
/// 1.2e-05, dinf 3.0e-09, gap 2.0e-03 (neither the residuals nor mu halved in 10
/// iterations)". The messages of kSolverFailed end with it.
std::string NoConclusionReason(const sdp::SolverSummary& s);

/// The solver summary as a JSON object string (for gain files).
std::string SolverSummaryJson(const sdp::SolverSummary& s, const std::string& backend);

}  // namespace rampart::design
