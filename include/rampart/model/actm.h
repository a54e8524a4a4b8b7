// The ramp-connected asymmetric cell transmission model (ACTM) of the seed
// paper, section II (docs/model.md has every equation with its paper number).
//
// Units throughout: densities in vehicles per metre, flows in vehicles per
// second, lengths in metres, times in seconds.
//
// State ordering (paper section II, docs/paper-notes.md section 1), n = N + NI + NO:
//   x = [rho_1 .. rho_N, rhohat_(on-ramp 1) .. , rhocheck_(off-ramp 1) .. ]
// Input ordering, m = 2 + NI + NO:
//   u = [f_in, f_out, fhat_(on-ramp 1) .., fcheck_(off-ramp 1) ..]
// Indices in this API are 0-based; files and messages use the paper's 1-based
// numbering (docs/file-formats.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace rampart::model {

/// Triangular fundamental diagram, per lane (paper eq. triangular_model).
struct FundamentalDiagram {
  double free_flow_speed = 28.8889;       ///< v_f [m/s]
  double congestion_wave_speed = 6.6667;  ///< w_c [m/s]
  double critical_density = 0.0249;       ///< rho_c [veh/m]
  double jam_density = 0.1333;            ///< rho_m [veh/m]
  /// v_f rho_c [veh/s].
  double Capacity() const { return free_flow_speed * critical_density; }
};

/// Static layout of a freeway stretch with ramps.
struct Network {
  int num_sections = 0;        ///< N
  /// l [m]: the reference cell length, the length of every section and ramp that
  /// `cell_lengths`, `on_ramp_lengths` or `off_ramp_lengths` do not set.
  double cell_length = 200.0;
  double time_step = 1.0;      ///< T [s]
  FundamentalDiagram fd;
  std::vector<int> on_ramp_sections;   ///< sorted 0-based sections with an on-ramp (size NI)
  std::vector<int> off_ramp_sections;  ///< sorted 0-based sections with an off-ramp (size NO)
  /// Lanes per section (size N), or empty for one lane everywhere. A section with
  /// `a` lanes has critical density a rho_c, jam density a rho_m, capacity a v_f rho_c
  /// (speeds unchanged). Ramps always have one lane.
  std::vector<int> lanes;
  /// Capacity C_i [veh/s] per section (size N), or empty for `lanes v_f rho_c` everywhere
  /// (docs/model.md, "Capacity per cell"). A section with C_i below `lanes v_f rho_c` has a
  /// trapezoidal diagram: demand min(v_f rho, C_i), supply min(C_i, w_c (rho_m - rho)), and
  /// its merge cap (xi / w_c) C_i. Ramps keep v_f rho_c.
  std::vector<double> capacities;
  /// Geometry (docs/model.md, "Geometry"): lengths [m] per section (size N), per on-ramp
  /// (size NI) and per off-ramp (size NO), each empty for `cell_length` everywhere.
  std::vector<double> cell_lengths;
  std::vector<double> on_ramp_lengths;
  std::vector<double> off_ramp_lengths;
  /// When true, a simulation keeps the mainline and on-ramp demand that the first cell
  /// or the ramp cannot take in an insertion queue (vehicles wait instead of vanishing;
  /// Simulate, docs/model.md "Upstream queue"). The model's step F(x, u) is unchanged.
  bool upstream_queue = false;

  int NumOnRamps() const { return static_cast<int>(on_ramp_sections.size()); }
  int NumOffRamps() const { return static_cast<int>(off_ramp_sections.size()); }
  int NumStates() const { return num_sections + NumOnRamps() + NumOffRamps(); }
  int NumInputs() const { return 2 + NumOnRamps() + NumOffRamps(); }
  int OnRampStateIndex(int on_ramp) const { return num_sections + on_ramp; }
  int OffRampStateIndex(int off_ramp) const { return num_sections + NumOnRamps() + off_ramp; }
  /// Human-readable 1-based name of state j: "section 3", "on-ramp 2 (section 4)", ...
  std::string StateName(int j) const;
  /// Lanes of section i (1 when `lanes` is empty).
  int Lanes(int section) const { return lanes.empty() ? 1 : lanes[section]; }
  /// Capacity C_i [veh/s] of section i: `capacities[i]`, or `v_f * CriticalDensity(i)`
  /// (lanes v_f rho_c) when `capacities` is empty.
  double SectionCapacity(int section) const;
  /// Length [m] of state j (section, on-ramp or off-ramp), `cell_length` unless set.
  double Length(int j) const;
  /// True when every section and ramp has the length `cell_length` (the paper's case).
  bool UniformLengths() const;
  /// Vehicles on the stretch, sum_j Length(j) x_j (l sum(x) when the lengths are uniform).
  double Vehicles(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Critical and jam density [veh/m] of state j (section j scaled by its lanes; ramps one lane).
  double CriticalDensity(int j) const;
  double JamDensity(int j) const;
  /// Jam densities of all states, size n: the upper corner of the invariant box [0, rho_m]^n.
  Eigen::VectorXd JamDensities() const;
  /// Critical densities of all states, size n.
  Eigen::VectorXd CriticalDensities() const;
  /// The on-ramp (0-based, -1 if none) and off-ramp of a section.
  int OnRampOfSection(int section) const;
  int OffRampOfSection(int section) const;

  /// Throws rampart::InputError (a std::invalid_argument) naming `source` and the
  /// field (scenario-file names, docs/file-formats.md) when a parameter is impossible:
  /// CFL v_f T / l_j <= 1 (and w_c T / l_j <= 1) for every cell j, positive lengths and speeds,
  /// 0 < rho_c < rho_m, ramp sections in range, sorted and unique, lanes >= 1,
  /// capacities (when set) one per section, finite, in (0, lanes v_f rho_c].
  void Validate(const std::string& source = "network") const;
  /// Relative mismatch of the fundamental diagram's continuity assumption
  /// v_f rho_c = w_c (rho_m - rho_c); 0.0047 for the paper's numbers.
  double ContinuityMismatch() const;
};

/// Time-varying quantities of one step.
struct StepInputs {
  Eigen::VectorXd u;     ///< boundary and ramp flows, size m [veh/s]
  Eigen::VectorXd beta;  ///< split ratio per off-ramp, size NO, in [0, 1]
  Eigen::VectorXd xi;    ///< on-ramp occupancy parameter per on-ramp, size NI, in [0, w_c] [m/s]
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
  kFreeFlowDemand,    ///< v_f * density (free-flow demand of a cell or ramp)
  kCapacity,          ///< a constant capacity v_f rho_c (possibly scaled)
  kCongestedSupply,   ///< w_c (rho_m - density): supply of a congested cell
  kDownstreamSupply,  ///< limited by the supply of the next cell or of the off-ramp
  kInput,             ///< limited by a boundary or ramp input u_k
  kMergeShare,        ///< on-ramp merge share xi (rho_m - rho_i)
  kMergeCap,          ///< on-ramp merge cap (xi / w_c) v_f rho_c
};
std::string ToString(BranchKind kind);

/// One branch: value = constant + sum_k x_coeffs[k].second * x[x_coeffs[k].first]
///                   + sum_k node_coeffs[k].second * v[node_coeffs[k].first].
struct Branch {
  BranchKind kind;
  double constant = 0.0;
  std::vector<std::pair<int, double>> x_coeffs;
  std::vector<std::pair<int, double>> node_coeffs;  ///< only nodes with a smaller index
  std::string description;                          ///< e.g. "v_f rho_3"
};

/// A min node, v_j = min_b branches[b].
struct MinNode {
  std::string name;  ///< e.g. "q_3 (outflow of section 3)", "r_2 (on-ramp 2 merge)"
  std::vector<Branch> branches;
  int free_flow_branch = 0;  ///< the branch active in uncongested traffic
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
  /// For each row of `inequalities`: the node and the non-active branch it compares with.
  std::vector<std::pair<int, int>> row_node_branch;
};

/// The min structure of f at given inputs (branch coefficients depend on beta, xi, u).
///
/// The node list and every node's branch list have a fixed shape for a network
/// (independent of the inputs), so a Regime or a Region's `allowed` table is valid
/// for every step. A branch whose coefficient would divide by zero (beta = 0 or
/// beta = 1, docs/model.md) is kept as an *omitted* branch: constant = +infinity,
/// no coefficients; it is never active.
///
/// Nodes, in topological order (docs/model.md section "min graph"):
///   S_i       supply of section i              [capacity (free flow), w_c (rho_m - rho_i)]
///   r_j       merge flow of on-ramp j          [v_f rhohat_j (free), xi (rho_m - rho_i), (xi/w_c)
///   v_f rho_c] Scheck_l  supply of off-ramp l             [capacity (free), w_c (rho_m -
///   rhocheck_l)] q_0       inflow into section 1            [f_in (free), S_1 - r_1] o_i total
///   outflow of section i       [v_f rho_i (free), capacity,
///                                               (off-ramp only) Scheck_l / beta,
///                                               (S_{i+1} - r_{i+1}) / (1 - beta), or f_out / (1 -
///                                               beta) for i = N]
///   rhat_j    inflow into on-ramp j            [fhat_j (free), capacity, w_c (rho_m - rhohat_j)]
///   scheck_l  outflow of off-ramp l            [v_f rhocheck_l (free), capacity, fcheck_l]
/// Mainline flow q_i = (1 - beta_i) o_i, off-ramp flow s_i = beta_i o_i.
struct MinGraph {
  std::vector<MinNode> nodes;
  /// f = (T / l) * output * v + linear_part * x: sparse n x num_nodes matrix given as dense (small
  /// n).
  Eigen::MatrixXd output;
  /// T / l [1/m * s].
  double scale = 0.0;
  /// I - A (n x n) when the model's A is not the identity; empty (0 x 0) when A = I.
  Eigen::MatrixXd linear_part;

  /// Node indices by role (0-based; -1 where the network has no such element).
  std::vector<int> section_supply;    ///< S_i, size N
  std::vector<int> on_ramp_merge;     ///< r_j, size NI
  std::vector<int> off_ramp_supply;   ///< Scheck_l, size NO
  int inflow = -1;                    ///< q_0
  std::vector<int> section_outflow;   ///< o_i, size N
  std::vector<int> on_ramp_inflow;    ///< rhat_j, size NI
  std::vector<int> off_ramp_outflow;  ///< scheck_l, size NO

  int NumNodes() const { return static_cast<int>(nodes.size()); }
  /// Generic evaluation (the reference for ActmModel::EvaluateF): node values v
  /// (size num_nodes) and, if `active` is not null, the active branch of every node
  /// (ties go to the lowest branch index).
  void EvaluateNodes(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* values,
                     Regime* active = nullptr) const;
  /// f(x) from the graph: (T / l) output v(x) + linear_part x, size n.
  Eigen::VectorXd EvaluateF(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Affine form of f on a regime (see RegimeAffine). Throws std::invalid_argument
  /// when the regime has the wrong size, an index out of range or an omitted branch.
  RegimeAffine Affine(const Regime& regime) const;
  /// Jacobian of f (n x n) with the given active branches.
  Eigen::MatrixXd Jacobian(const Regime& regime) const;
};

/// An operating region: a box of states and the set of branches each node may take.
struct Region {
  std::string name;              ///< "full", "uncongested" or a user name
  Eigen::VectorXd lower, upper;  ///< box, size n
  /// allowed[j][b] true when node j may use branch b (empty means all allowed).
  std::vector<std::vector<bool>> allowed;
};

/// Entry-wise interval enclosure of the Jacobian of f over a box.
struct JacobianEnclosure {
  Eigen::MatrixXd lower, upper;  ///< n x n
  /// True when some node has no allowed branch that can be active on the box: the
  /// region is empty, lower = upper = 0 (vacuously valid).
  bool region_empty = false;
  /// possibly_active[j][b]: branch b of node j may be active somewhere in the region.
  std::vector<std::vector<bool>> possibly_active;
  /// |J|_2 <= || max(|lower|, |upper|) ||_2: a certified Lipschitz bound on the box.
  double SpectralNormUpperBound() const;
};

/// The model: F(x, u) = A x + f(x, u), A = I by default (paper eq. state_space_gen).
class ActmModel {
 public:
  explicit ActmModel(Network network);  // validates; A = I
  /// With a chosen linear part: F(x, u) = A x + f(x, u) keeps the ACTM dynamics F
  /// and moves the rest into f = F - A x. `state_matrix` is n x n. Throws
  /// rampart::InputError on a wrong size or a non-finite entry.
  ActmModel(Network network, const Eigen::Ref<const Eigen::MatrixXd>& state_matrix);

  /// A (n x n): the identity unless set by the constructor.
  Eigen::MatrixXd StateMatrix() const;
  bool state_matrix_is_identity() const { return linear_part_.size() == 0; }

  const Network& network() const { return network_; }
  int num_states() const { return network_.NumStates(); }
  int num_inputs() const { return network_.NumInputs(); }

  /// Checks sizes and ranges of the step inputs; throws std::invalid_argument naming the field.
  void ValidateInputs(const StepInputs& inputs) const;

  /// f(x, u) = F(x, u) - A x (paper section II; with A = I, f is the paper's flow
  /// term (T / l)(inflow - outflow) of every cell). `f` must have size n. No
  /// allocation; inputs are not validated here (call ValidateInputs once).
  void EvaluateF(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                 Eigen::Ref<Eigen::VectorXd> f) const;
  /// x[k+1] = F(x, u) = A x + f(x, u). `x_next` may not alias `x`. No allocation when A = I.
  void Step(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
            Eigen::Ref<Eigen::VectorXd> x_next) const;
  /// Step that also reports the boundary inflow and outflow of the step [veh/s]
  /// (see BoundaryFlows), from the same kernel pass.
  void Step(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
            Eigen::Ref<Eigen::VectorXd> x_next, double* inflow, double* outflow) const;
  /// Boundary inflow minus outflow [veh/s] of the step (for conservation checks):
  /// q_0 + sum_j rhat_j - q_N - sum_l scheck_l.
  double NetBoundaryFlow(const Eigen::Ref<const Eigen::VectorXd>& x,
                         const StepInputs& inputs) const;
  /// The two parts of NetBoundaryFlow [veh/s]: inflow = q_0 + sum_j rhat_j,
  /// outflow = q_N + sum_l scheck_l.
  void BoundaryFlows(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                     double* inflow, double* outflow) const;
  /// What each origin delivers in the step [veh/s], size 1 + NI: q_0 = min(f_in, sigma_1)
  /// and rhat_j = min(fhat_j, v_f rho_c, w_c (rho_m - rhohat_j)) (the upstream queue's
  /// outflow). No allocation.
  void OriginFlows(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                   Eigen::Ref<Eigen::VectorXd> delivered) const;

  /// The min graph at these inputs.
  MinGraph BuildMinGraph(const StepInputs& inputs) const;
  /// Refreshes, in place, every input-dependent coefficient of a graph built by
  /// BuildMinGraph for this network, so that *graph equals BuildMinGraph(inputs).
  /// Much cheaper than a build (no allocation unless beta crosses 0 or 1 and a
  /// branch's coefficient list changes). Throws rampart::InputError on a graph of
  /// another shape or bad inputs.
  void UpdateMinGraph(const StepInputs& inputs, MinGraph* graph) const;
  /// The regime active at x (ties go to the lowest branch index).
  Regime ActiveRegime(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs) const;
  /// The analytic Jacobian of f at x with the active branches.
  Eigen::MatrixXd Jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                           Regime* active = nullptr) const;
  /// Affine form and defining inequalities of a regime.
  RegimeAffine Affine(const Regime& regime, const StepInputs& inputs) const;

  /// Entry-wise Jacobian enclosure over a region (box and allowed branches).
  JacobianEnclosure EncloseJacobian(const Region& region, const StepInputs& inputs) const;
  /// The same on a graph of this network at the step's inputs (BuildMinGraph or
  /// UpdateMinGraph, so that a loop over steps builds it once). With jacobian_bounds
  /// false only region_empty and possibly_active are computed (lower, upper left empty).
  JacobianEnclosure EncloseJacobian(const Region& region, const MinGraph& graph, bool jacobian_bounds = true) const;

  /// Regions: the full box [0, rho_m]^n with all branches; the uncongested region
  /// (every node on its free-flow branch, branch 0, densities in [0, rho_c]). The
  /// graph's shape does not depend on the inputs, so neither does the region; the
  /// inputs are only validated. Per-state bounds follow the lanes (Network::JamDensity).
  Region FullRegion() const;
  Region UncongestedRegion(const StepInputs& inputs) const;
  /// True when x is in the region's box and every node's active branch is allowed.
  bool InRegion(const Region& region, const Eigen::Ref<const Eigen::VectorXd>& x,
                const StepInputs& inputs) const;
  /// The same on a graph of this network at the step's inputs (built once for many x).
  bool InRegion(const Region& region, const Eigen::Ref<const Eigen::VectorXd>& x, const MinGraph& graph) const;

 private:
  // The hand-written kernel: writes the flow term (T/l)(in - out) of every state
  // into `flow` (may be null) and the boundary inflow and outflow [veh/s].
  void Kernel(const double* x, const StepInputs& inputs, double* flow, double* inflow,
              double* outflow) const;

  Network network_;
  int num_sections_ = 0, num_on_ = 0, num_off_ = 0;
  double scale_ = 0.0;               // T / l
  std::vector<double> state_scale_;  // per state: T / l_j
  std::vector<double> row_ratio_;    // per state: l / l_j (1 when uniform)
  std::vector<double> capacity_;     // per section: Network::SectionCapacity
  std::vector<double> jam_;          // per section: lanes rho_m
  std::vector<int> on_of_section_;   // on-ramp index or -1
  std::vector<int> off_of_section_;  // off-ramp index or -1
  Eigen::MatrixXd linear_part_;      // I - A, empty when A = I
};

}  // namespace rampart::model
