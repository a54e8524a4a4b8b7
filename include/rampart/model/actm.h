// The ramp-connected asymmetric cell transmission model (ACTM) of the seed
// paper, section II (docs/model.md has every equation with its paper number).
//
// Units throughout: densities in vehicles per metre, flows in vehicles per
// second, lengths in metres, times in seconds.
//
// State ordering (paper section II, NOTES.md section 1), n = N + NI + NO:
//   x = [rho_1 .. rho_N, rhohat_(on-ramp 1) .. , rhocheck_(off-ramp 1) .. ]
// Input ordering, m = 2 + NI + NO:
//   u = [f_in, f_out, fhat_(on-ramp 1) .., fcheck_(off-ramp 1) ..]
// Indices in this API are 0-based; files and messages use the paper's 1-based
// numbering (docs/file-formats.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace rampart::model {

/// Triangular fundamental diagram, per lane (paper eq. triangular_model).
struct FundamentalDiagram {
  double free_flow_speed = 28.8889;        ///< v_f [m/s]
  double congestion_wave_speed = 6.6667;   ///< w_c [m/s]
  double critical_density = 0.0249;        ///< rho_c [veh/m]
  double jam_density = 0.1333;             ///< rho_m [veh/m]
  /// v_f rho_c [veh/s].
  double Capacity() const { return free_flow_speed * critical_density; }
};

/// Static layout of a freeway stretch with ramps.
struct Network {
  int num_sections = 0;                   ///< N
  double cell_length = 200.0;             ///< l [m], every section and ramp
  double time_step = 1.0;                 ///< T [s]
  FundamentalDiagram fd;
  std::vector<int> on_ramp_sections;      ///< sorted 0-based sections with an on-ramp (size NI)
  std::vector<int> off_ramp_sections;     ///< sorted 0-based sections with an off-ramp (size NO)

  int NumOnRamps() const { return static_cast<int>(on_ramp_sections.size()); }
  int NumOffRamps() const { return static_cast<int>(off_ramp_sections.size()); }
  int NumStates() const { return num_sections + NumOnRamps() + NumOffRamps(); }
  int NumInputs() const { return 2 + NumOnRamps() + NumOffRamps(); }
  int OnRampStateIndex(int on_ramp) const { return num_sections + on_ramp; }
  int OffRampStateIndex(int off_ramp) const { return num_sections + NumOnRamps() + off_ramp; }
  /// Human-readable 1-based name of state j: "section 3", "on-ramp 2 (section 4)", ...
  std::string StateName(int j) const;

  /// Throws std::invalid_argument naming the field when a parameter is impossible:
  /// CFL v_f T / l <= 1 (and w_c T / l <= 1), positive lengths and speeds,
  /// 0 < rho_c < rho_m, ramp sections in range, sorted and unique.
  void Validate() const;
  /// Relative mismatch of the fundamental diagram's continuity assumption
  /// v_f rho_c = w_c (rho_m - rho_c); 0.0047 for the paper's numbers.
  double ContinuityMismatch() const;
};

/// Time-varying quantities of one step.
struct StepInputs {
  Eigen::VectorXd u;      ///< boundary and ramp flows, size m [veh/s]
  Eigen::VectorXd beta;   ///< split ratio per off-ramp, size NO, in [0, 1]
  Eigen::VectorXd xi;     ///< on-ramp occupancy parameter per on-ramp, size NI, in [0, w_c] [m/s]
};

// ---------------------------------------------------------------------------
// The model's min operations as data.
//
// Every flow of the model is a min of affine branches. A branch is affine in the
// state x and in the values of earlier min nodes (nodes are in topological
// order), so f(x, u) = (T / l) * D * v(x, u) where v is the vector of node values.
// With every node's active branch fixed (a regime), f is affine in x.

/// What a branch means physically; used to name regimes and witnesses.
enum class BranchKind {
  kFreeFlowDemand,   ///< v_f * density (free-flow demand of a cell or ramp)
  kCapacity,         ///< a constant capacity v_f rho_c (possibly scaled)
  kCongestedSupply,  ///< w_c (rho_m - density): supply of a congested cell
  kDownstreamSupply, ///< limited by the supply of the next cell or of the off-ramp
  kInput,            ///< limited by a boundary or ramp input u_k
  kMergeShare,       ///< on-ramp merge share xi (rho_m - rho_i)
  kMergeCap,         ///< on-ramp merge cap (xi / w_c) v_f rho_c
};
std::string ToString(BranchKind kind);

/// One branch: value = constant + sum_k x_coeffs[k].second * x[x_coeffs[k].first]
///                   + sum_k node_coeffs[k].second * v[node_coeffs[k].first].
struct Branch {
  BranchKind kind;
  double constant = 0.0;
  std::vector<std::pair<int, double>> x_coeffs;
  std::vector<std::pair<int, double>> node_coeffs;  ///< only nodes with a smaller index
  std::string description;  ///< e.g. "v_f rho_3"
};

/// A min node, v_j = min_b branches[b].
struct MinNode {
  std::string name;            ///< e.g. "q_3 (outflow of section 3)", "r_2 (on-ramp 2 merge)"
  std::vector<Branch> branches;
  int free_flow_branch = 0;    ///< the branch active in uncongested traffic
};

/// The min structure of f at given inputs (branch coefficients depend on beta, xi, u).
struct MinGraph {
  std::vector<MinNode> nodes;
  /// f = (T / l) * output * v: sparse n x num_nodes matrix given as dense (small n).
  Eigen::MatrixXd output;
  int NumNodes() const { return static_cast<int>(nodes.size()); }
};

/// A regime: one active branch per node.
struct Regime {
  std::vector<int> active;  ///< size num_nodes
};

/// The affine form of f on a regime, f(x) = jacobian * x + offset, and the
/// polyhedron on which the regime is the active one: inequalities * x <= bounds
/// (each row says "the active branch is not larger than another branch").
struct RegimeAffine {
  Eigen::MatrixXd jacobian;
  Eigen::VectorXd offset;
  Eigen::MatrixXd inequalities;
  Eigen::VectorXd bounds;
};

/// An operating region: a box of states and the set of branches each node may take.
struct Region {
  std::string name;                 ///< "full", "uncongested" or a user name
  Eigen::VectorXd lower, upper;     ///< box, size n
  /// allowed[j][b] true when node j may use branch b (empty means all allowed).
  std::vector<std::vector<bool>> allowed;
};

/// Entry-wise interval enclosure of the Jacobian of f over a box.
struct JacobianEnclosure {
  Eigen::MatrixXd lower, upper;  ///< n x n
  /// |J|_2 <= || max(|lower|, |upper|) ||_2: a certified Lipschitz bound on the box.
  double SpectralNormUpperBound() const;
};

/// The model: F(x, u) = A x + f(x, u), A = I by default (paper eq. state_space_gen).
class ActmModel {
 public:
  explicit ActmModel(Network network);  // validates

  const Network& network() const { return network_; }
  int num_states() const { return network_.NumStates(); }
  int num_inputs() const { return network_.NumInputs(); }

  /// Checks sizes and ranges of the step inputs; throws std::invalid_argument naming the field.
  void ValidateInputs(const StepInputs& inputs) const;

  /// f(x, u) (paper section II). `f` must have size n. No allocation.
  void EvaluateF(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                 Eigen::Ref<Eigen::VectorXd> f) const;
  /// x[k+1] = x + f(x, u) (A = I).
  void Step(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
            Eigen::Ref<Eigen::VectorXd> x_next) const;
  /// Boundary inflow minus outflow [veh/s] of the step (for conservation checks).
  double NetBoundaryFlow(const Eigen::Ref<const Eigen::VectorXd>& x,
                         const StepInputs& inputs) const;

  /// The min graph at these inputs.
  MinGraph BuildMinGraph(const StepInputs& inputs) const;
  /// The regime active at x (ties go to the lowest branch index).
  Regime ActiveRegime(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs) const;
  /// The analytic Jacobian of f at x with the active branches.
  Eigen::MatrixXd Jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                           Regime* active = nullptr) const;
  /// Affine form and defining inequalities of a regime.
  RegimeAffine Affine(const Regime& regime, const StepInputs& inputs) const;

  /// Entry-wise Jacobian enclosure over a region (box and allowed branches).
  JacobianEnclosure EncloseJacobian(const Region& region, const StepInputs& inputs) const;

  /// Regions: the full box [0, rho_m]^n with all branches; the uncongested region
  /// (every node on its free-flow branch, densities in [0, rho_c]).
  Region FullRegion() const;
  Region UncongestedRegion(const StepInputs& inputs) const;
  /// True when x is in the region's box and every node's active branch is allowed.
  bool InRegion(const Region& region, const Eigen::Ref<const Eigen::VectorXd>& x,
                const StepInputs& inputs) const;

 private:
  Network network_;
};

}  // namespace rampart::model
