// The gain-file format (docs/file-formats.md, "gain file"): the versioned JSON file and
// the same content as a MATLAB level-5 .mat file, read and encoded here, below design, so
// that every module that consumes gain files (verify, the CLI) needs no design code.
// The certificate a gain file carries is recomputed by rampart::design
// (design/gain_file.h: RecheckCertificate), which is also the only writer of a gain file:
// it writes a file only when its recheck holds.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "rampart/model/actm.h"
#include "rampart/model/gain_schedule.h"
#include "rampart/model/noise_weights.h"
#include "rampart/model/scenario.h"

namespace rampart::model {

/// The certificate recomputed from stored numbers, independent of the solver.
/// Every LMI block B must satisfy lambda_max(B) <= -required_margin, where
/// required_margin = margin_factor * lambda_min(P) (relative to the scale of P).
struct Certificate {
  struct Block {
    std::string name;            ///< e.g. "decrease (LMI 1)", "output (LMI 2)"
    double max_eigenvalue = 0.0; ///< recomputed with Y = P L from the stored L and P
  };
  std::vector<Block> blocks;
  double p_min_eigenvalue = 0.0;
  double margin_factor = 0.0;
  double required_margin = 0.0;
  bool holds = false;
  /// "dense eigenvalues", or "sparse Cholesky (CHOLMOD)": then each max_eigenvalue is an
  /// upper bound on lambda_max (B + t I is proved negative definite by a factorization) and
  /// p_min_eigenvalue an upper bound on lambda_min(P), so the rule is checked no less strictly.
  std::string method;
};

/// One regime class of the switched formulation (docs/lmi-derivations.md, "switched"):
/// for every pair of states x, xhat both in `region`,
///   V(e[k+1]) <= (1 - alpha) V(e[k]) + beta |w[k]|^2,
/// with alpha < 1 (alpha <= 0: the class allows a growth of V by the factor 1 - alpha).
/// The branch geometry is the multiplier formulation's on `region`.
struct RegimeClass {
  std::string spec;                 ///< how the region was given ("full", "uncongested" or a file name)
  model::Region region;
  double alpha = 0.0;               ///< certified rate (negative: growth)
  double beta = 0.0;                ///< disturbance gain >= 0
  /// Grouped disturbance (GainFile::disturbance_groups other than "single"): one gain per
  /// group g, V(e[k+1]) <= (1 - alpha) V(e[k]) + sum_g beta_groups[g] |w_g[k]|^2, and
  /// beta >= max_g beta_groups[g] (the one-ball consequence). Empty: one ball.
  Eigen::VectorXd beta_groups;
  Eigen::VectorXd multipliers;      ///< one per free min node, >= 0
  Eigen::MatrixXd a_eff, d_free, branch_a, branch_b;  ///< rampart/design/theorem_one.h, MultiplierStructure
  std::vector<std::string> multiplier_names;
};

/// Everything needed to run and to re-certify the observer
///   xhat[k+1] = A xhat[k] + f(xhat[k], u[k]) - (A - I)... see docs/lmi-derivations.md
/// and its L-infinity bound
///   |z[k]| <= sqrt( mu1 (1 - alpha)^k e[0]' P e[0] + (mu0 mu1 + mu2) |w|_inf^2 ).
struct GainFile {
  std::string format = "rampart-gains";
  int version = 1;
  std::string formulation;          ///< "printed", "derived" or "multiplier"
  model::Region region;             ///< where the certificate holds
  Eigen::MatrixXd L;                ///< n x p observer gain
  Eigen::MatrixXd P;                ///< n x n Lyapunov matrix (scale as certified)
  Eigen::MatrixXd Y;                ///< n x p, Y = P L
  Eigen::MatrixXd A;                ///< n x n linear part used in the design
  Eigen::MatrixXd C;                ///< p x n
  Eigen::MatrixXd Bw;               ///< n x q
  Eigen::MatrixXd Dw;               ///< p x q
  Eigen::MatrixXd Z;                ///< nz x n performance output z = Z e
  double alpha = 0.0, mu0 = 0.0, mu1 = 0.0, mu2 = 0.0, mu = 0.0;
  double gamma = 0.0;               ///< Lipschitz constant (Lipschitz formulations)
  double epsilon = 0.0;             ///< S-procedure multiplier (Lipschitz formulations)
  Eigen::VectorXd multipliers;      ///< one per min node (multiplier formulation)
  std::string scenario_json;        ///< the scenario it was designed for, verbatim
  std::vector<std::string> sensor_names;  ///< 1-based names, row order of C
  std::string solver_summary_json;  ///< the SDP solver's summary
  double design_seconds = 0.0;      ///< wall time to compute the gain
  Certificate certificate;

  // Written by the design module (docs/file-formats.md, "gain file"):
  /// Multiplier formulation: the branch geometry the certificate is checked against
  /// (rampart/design/theorem_one.h, MultiplierStructure). Empty otherwise.
  Eigen::MatrixXd a_eff;            ///< n x n
  Eigen::MatrixXd d_free;           ///< n x F
  Eigen::MatrixXd branch_a;         ///< F x (n + F)
  Eigen::MatrixXd branch_b;         ///< F x (n + F)
  std::vector<std::string> multiplier_names;  ///< F names of the free 2-branch min nodes
  std::string a_source;             ///< "identity", "regime:uncongested", or the matrix file
  bool gamma_certified = false;     ///< gamma is a certified upper bound on the region
  double gamma_lower_bound = 0.0;   ///< sampled lower bound on the Lipschitz constant (0: not sampled)
  std::vector<std::string> warnings;  ///< e.g. "unsound assumption: gamma below the sampled lower bound"
  double mu0_normalised = 0.0;      ///< mu0' = mu0 mu1 of the normalised problem (mu^2 = mu0' + mu2)
  /// Switched formulation only (formulation "switched"): the regime classes, class 0
  /// being `region` with rate `alpha`. Empty otherwise.
  std::vector<RegimeClass> classes;
  /// The training run's weights behind Bw and Dw (noise_weights.h); absent: Bw = [I, 0],
  /// Dw = [0, I].
  NoiseWeights noise_weights;
  /// Switched formulation: how the disturbance w is split into groups, each with its own
  /// gain in every class (docs/lmi-derivations.md, "Disturbance groups"): "single" (one
  /// ball, no group data), "readings-process" or "per-channel". The map is
  /// DisturbanceGroupMap(disturbance_groups, n, p), stored for readers and rebuilt on recheck.
  std::string disturbance_groups = "single";
  std::vector<int> disturbance_group_of;  ///< q entries: the group of each channel of w
  /// The design objective's scale of each group, wbar_g [units of w]: the root mean square of
  /// |w_g| on a training run (`disturbance_scale_source`). Not part of the claim, which holds
  /// for every w; the invariant level sum_g beta_g wbar_g^2 / alpha assumes |w_g| <= wbar_g.
  Eigen::VectorXd disturbance_scale;
  std::string disturbance_scale_source;   ///< e.g. "protocol training run (seed 7)" or "equal"
  /// `rampart tune-observer`: the JSON object of the tuning that chose this design (its
  /// training runs, grid, every candidate's scores and the selection), verbatim; empty when
  /// the design was not tuned. Not part of the certificate.
  std::string tuning_json;
  /// Optional (docs/file-formats.md, "gain file", schedule): gains for regime classes of the
  /// estimate, used where the estimate leaves the region's upper bound on some section;
  /// L stays the gain on the region and the only certified one. Not with "switched".
  GainSchedule schedule;
};

/// The groups of the disturbance channels w = [w_process (n); w_readings (p)] (the layout of
/// Bw = [B1, 0], Dw = [0, D2]): "single" all in group 0; "readings-process" the n process
/// channels in group 0 and the p readings in group 1; "per-channel" channel i in group i.
/// Throws rampart::InputError for another name.
std::vector<int> DisturbanceGroupMap(const std::string& mode, int n, int p);
/// The number of groups of a map (1 + its largest entry; 0 for an empty map).
int NumDisturbanceGroups(const std::vector<int>& group_of);

/// Reads and validates a gain file; throws rampart::InputError naming the file and field.
GainFile ReadGainFile(const std::string& path);
/// The JSON text of a gain file (docs/file-formats.md, "gain file"), with `gains.certificate`
/// as its certificate. Writing it is rampart::design's (WriteGainFile: only certified files).
std::string EncodeGainJson(const GainFile& gains);
/// The same content as a MATLAB level-5 .mat file (model/mat5.h), certificate included.
std::string EncodeGainMat(const GainFile& gains);

/// The scenario embedded in a gain file (the paper's case study when it has none);
/// relative paths in it resolve against the gain file's folder. Throws rampart::InputError.
model::Scenario EmbeddedScenario(const GainFile& gains, const std::string& path);

/// The one size check of a gain file against a network: n states (C, L, P, A, Bw, Z,
/// region), p sensors (C, L, Dw), q disturbances (Bw, Dw). Throws rampart::InputError
/// naming `path` and the field.
void CheckFits(const GainFile& gains, const model::Network& network, const std::string& path);
/// The same against a scenario and, when `same_sensors`, C is the scenario's sensor layout.
void CheckFits(const GainFile& gains, const model::Scenario& scenario, const std::string& path,
               bool same_sensors);

/// The bound a switched gain file claims along a run (docs/lmi-derivations.md, "switched"):
/// B[k+1] = min over the applicable classes c of (1 - alpha_c) B[k] + beta_c |w[k]|^2.
struct SwitchedBound {
  std::vector<double> alpha, beta;
  std::vector<Eigen::VectorXd> beta_groups;  ///< per class; empty entries: one ball
  std::vector<int> group_of;                  ///< the gain file's disturbance_group_of
  double mu1 = 0.0, mu2 = 0.0;
  Eigen::MatrixXd p_inverse_diagonal;  ///< n x 1: (P^-1)_ii, for the per-cell bound
  static SwitchedBound FromGains(const GainFile& gains);
  int num_classes() const { return static_cast<int>(alpha.size()); }
  /// B[k+1] from B[k] and |w[k]|^2 over the classes with applicable[c] != 0; returns a
  /// negative number when no class applies (the certificate makes no claim from then on).
  /// `chosen` (optional) receives the class used.
  double Step(double b, double w2, const std::vector<char>& applicable, int* chosen = nullptr) const;
  /// The same with the disturbance itself: class c's update uses
  /// sum_g beta_groups[c][g] |w_g|^2 when the class has group gains, beta_c |w|^2 otherwise.
  double StepWith(double b, const Eigen::Ref<const Eigen::VectorXd>& w, const std::vector<char>& applicable,
                  int* chosen = nullptr) const;
  /// |e_i| <= sqrt(B (P^-1)_ii): the largest |e_i| on the ellipsoid e'Pe <= B [veh/m].
  double CellBound(double b, int i) const;
};

}  // namespace rampart::model
