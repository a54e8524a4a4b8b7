// The ACTM of the seed paper, section II (docs/model.md): network checks, the
// hand-written flow kernel, the min graph, regimes, Jacobians and their enclosure.
#include "rampart/model/actm.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "rampart/model/input_error.h"

namespace rampart::model {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double v) { return fmt::format("{:.6g}", v); }

bool IsSortedUnique(const std::vector<int>& v) {
  for (size_t k = 1; k < v.size(); ++k)
    if (v[k] <= v[k - 1]) return false;
  return true;
}

inline double Min3(double a, double b, double c) { return std::min(a, std::min(b, c)); }

}  // namespace

std::string ToString(BranchKind kind) {
  switch (kind) {
    case BranchKind::kFreeFlowDemand:
      return "free-flow demand";
    case BranchKind::kCapacity:
      return "capacity";
    case BranchKind::kCongestedSupply:
      return "congested supply";
    case BranchKind::kDownstreamSupply:
      return "downstream supply";
    case BranchKind::kInput:
      return "input";
    case BranchKind::kMergeShare:
      return "merge share";
    case BranchKind::kMergeCap:
      return "merge cap";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------
// Network

std::string Network::StateName(int j) const {
  if (j < 0 || j >= NumStates()) return fmt::format("state {} (out of range)", j + 1);
  if (j < num_sections) return fmt::format("section {}", j + 1);
  if (j < num_sections + NumOnRamps()) {
    const int k = j - num_sections;
    return fmt::format("on-ramp {} (section {})", k + 1, on_ramp_sections[k] + 1);
  }
  const int k = j - num_sections - NumOnRamps();
  return fmt::format("off-ramp {} (section {})", k + 1, off_ramp_sections[k] + 1);
}

double Network::Length(int j) const {
  if (j < num_sections) return cell_lengths.empty() ? cell_length : cell_lengths[j];
  if (j < num_sections + NumOnRamps())
    return on_ramp_lengths.empty() ? cell_length : on_ramp_lengths[j - num_sections];
  return off_ramp_lengths.empty() ? cell_length
                                  : off_ramp_lengths[j - num_sections - NumOnRamps()];
}

bool Network::UniformLengths() const {
  for (int j = 0; j < NumStates(); ++j)
    if (Length(j) != cell_length) return false;
  return true;
}

double Network::Vehicles(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  if (UniformLengths()) return cell_length * x.sum();
  double v = 0.0;
  for (int j = 0; j < NumStates(); ++j) v += Length(j) * x[j];
  return v;
}

double Network::CriticalDensity(int j) const {
  return j < num_sections ? Lanes(j) * fd.critical_density : fd.critical_density;
}
double Network::JamDensity(int j) const {
  return j < num_sections ? Lanes(j) * fd.jam_density : fd.jam_density;
}
Eigen::VectorXd Network::JamDensities() const {
  Eigen::VectorXd v(NumStates());
  for (int j = 0; j < NumStates(); ++j) v[j] = JamDensity(j);
  return v;
}
Eigen::VectorXd Network::CriticalDensities() const {
  Eigen::VectorXd v(NumStates());
  for (int j = 0; j < NumStates(); ++j) v[j] = CriticalDensity(j);
  return v;
}
int Network::OnRampOfSection(int section) const {
  auto it = std::lower_bound(on_ramp_sections.begin(), on_ramp_sections.end(), section);
  return (it != on_ramp_sections.end() && *it == section)
             ? static_cast<int>(it - on_ramp_sections.begin())
             : -1;
}
int Network::OffRampOfSection(int section) const {
  auto it = std::lower_bound(off_ramp_sections.begin(), off_ramp_sections.end(), section);
  return (it != off_ramp_sections.end() && *it == section)
             ? static_cast<int>(it - off_ramp_sections.begin())
             : -1;
}

void Network::Validate(const std::string& source) const {
  auto positive = [&](double v, const char* field) {
    if (!std::isfinite(v) || v <= 0.0)
      throw InputError(source, field, "a finite positive number", Num(v));
  };
  if (num_sections < 1)
    throw InputError(source, "num_sections", "at least 1 section", std::to_string(num_sections));
  positive(cell_length, "cell_length_m");
  positive(time_step, "time_step_s");
  positive(fd.free_flow_speed, "free_flow_speed_m_per_s");
  positive(fd.congestion_wave_speed, "congestion_wave_speed_m_per_s");
  positive(fd.critical_density, "critical_density_veh_per_m");
  positive(fd.jam_density, "jam_density_veh_per_m");
  if (fd.critical_density >= fd.jam_density)
    throw InputError(source, "critical_density_veh_per_m",
                     "0 < rho_c < rho_m = " + Num(fd.jam_density), Num(fd.critical_density));
  // Per-cell lengths: sizes and signs first, then the CFL condition of every cell.
  auto check_lengths = [&](const std::vector<double>& v, int count, const char* field,
                           const char* per) {
    if (v.empty()) return;
    if (static_cast<int>(v.size()) != count)
      throw InputError(source, field, fmt::format("an array of {} lengths (one per {})", count, per),
                       fmt::format("{} entries", v.size()));
    for (size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]) || v[k] <= 0.0)
        throw InputError(source, fmt::format("{}[{}]", field, k + 1),
                         "a finite positive length [m]", Num(v[k]));
  };
  check_lengths(cell_lengths, num_sections, "cell_length_m", "section");
  check_lengths(on_ramp_lengths, NumOnRamps(), "on_ramp_length_m", "on-ramp");
  check_lengths(off_ramp_lengths, NumOffRamps(), "off_ramp_length_m", "off-ramp");
  // CFL v_f T / l_j <= 1 and w_c T / l_j <= 1 (paper section II) in every cell; with one
  // length this is the paper's single check on `cell_length_m`. The ramp lists are
  // checked below, so the shortest cell is found only once their sizes are known to fit.
  double shortest = cell_length;
  std::string where;
  if (!UniformLengths() || !cell_lengths.empty()) {
    auto consider = [&](double v, std::string name) {
      if (where.empty() || v < shortest) {
        shortest = v;
        where = std::move(name);
      }
    };
    for (int i = 0; i < num_sections; ++i)
      consider(Length(i), cell_lengths.empty() ? "cell_length_m"
                                               : fmt::format("cell_length_m[{}]", i + 1));
    for (int j = 0; j < NumOnRamps(); ++j)
      consider(Length(num_sections + j), on_ramp_lengths.empty()
                                             ? "cell_length_m"
                                             : fmt::format("on_ramp_length_m[{}]", j + 1));
    for (int l = 0; l < NumOffRamps(); ++l)
      consider(Length(num_sections + NumOnRamps() + l),
               off_ramp_lengths.empty() ? "cell_length_m"
                                        : fmt::format("off_ramp_length_m[{}]", l + 1));
  }
  const std::string at = where.empty() ? std::string() : " at " + where;
  const double cfl = fd.free_flow_speed * time_step / shortest;
  if (cfl > 1.0)
    throw InputError(source, "time_step_s",
                     where.empty() ? "the CFL condition v_f T / l <= 1 (paper section II)"
                                   : "the CFL condition v_f T / l <= 1 (paper section II) in every cell",
                     fmt::format("v_f T / l = {} * {} / {} = {:.6g}{}", Num(fd.free_flow_speed),
                                 Num(time_step), Num(shortest), cfl, at));
  const double cflw = fd.congestion_wave_speed * time_step / shortest;
  if (cflw > 1.0)
    throw InputError(source, "time_step_s",
                     where.empty() ? "w_c T / l <= 1" : "w_c T / l <= 1 in every cell",
                     fmt::format("w_c T / l = {:.6g}{}", cflw, at));
  auto check_ramps = [&](const std::vector<int>& v, const char* field) {
    for (size_t k = 0; k < v.size(); ++k)
      if (v[k] < 0 || v[k] >= num_sections)
        throw InputError(source, fmt::format("{}[{}]", field, k + 1),
                         fmt::format("a section number in 1..{}", num_sections),
                         std::to_string(v[k] + 1));
    if (!IsSortedUnique(v))
      throw InputError(source, field, "section numbers sorted increasing without repeats",
                       "an unsorted or repeated list");
  };
  check_ramps(on_ramp_sections, "on_ramp_sections");
  check_ramps(off_ramp_sections, "off_ramp_sections");
  if (!lanes.empty()) {
    if (static_cast<int>(lanes.size()) != num_sections)
      throw InputError(source, "lanes",
                       fmt::format("an array of {} lane counts (one per section)", num_sections),
                       fmt::format("{} entries", lanes.size()));
    for (size_t k = 0; k < lanes.size(); ++k)
      if (lanes[k] < 1)
        throw InputError(source, fmt::format("lanes[{}]", k + 1), "an integer >= 1",
                         std::to_string(lanes[k]));
  }
}

double Network::ContinuityMismatch() const {
  const double cap = fd.free_flow_speed * fd.critical_density;
  const double back = fd.congestion_wave_speed * (fd.jam_density - fd.critical_density);
  return std::abs(back - cap) / cap;
}

// ---------------------------------------------------------------------------
// Spectral norm bound

double JacobianEnclosure::SpectralNormUpperBound() const {
  const Eigen::MatrixXd m = lower.cwiseAbs().cwiseMax(upper.cwiseAbs());
  if (m.size() == 0) return 0.0;
  // Bound 1: ||M||_2 <= sqrt(||M||_1 ||M||_inf) (always valid).
  const double norm1 = m.colwise().sum().maxCoeff();
  const double norm_inf = m.rowwise().sum().maxCoeff();
  double bound = std::sqrt(norm1 * norm_inf);
  if (bound == 0.0) return 0.0;
  // Bound 2: Collatz-Wielandt. B = M'M is nonnegative and symmetric PSD, so for any
  // positive v, lambda_max(B) = rho(B) <= max_i (B v)_i / v_i. Power iteration makes v
  // close to the Perron vector, which makes the bound tight.
  const Eigen::MatrixXd b = m.transpose() * m;
  Eigen::VectorXd v = Eigen::VectorXd::Ones(b.rows());
  for (int it = 0; it < 500; ++it) {
    Eigen::VectorXd w = b * v;
    const double top = w.maxCoeff();
    if (top <= 0.0) break;
    w /= top;
    // Keep v strictly positive (zero rows of B give ratio 0 below either way).
    w = w.cwiseMax(1e-12);
    const double change = (w - v).cwiseAbs().maxCoeff();
    v = w;
    if (change < 1e-13) break;
  }
  const Eigen::VectorXd bv = b * v;
  double ratio = 0.0;
  for (int i = 0; i < v.size(); ++i) ratio = std::max(ratio, bv[i] / v[i]);
  // Relative 1e-12 covers the rounding of the products above.
  bound = std::min(bound, std::sqrt(ratio));
  return bound * (1.0 + 1e-12);
}

// ---------------------------------------------------------------------------
// ActmModel: construction and the hand-written kernel

ActmModel::ActmModel(Network network) : network_(std::move(network)) {
  network_.Validate();
  num_sections_ = network_.num_sections;
  num_on_ = network_.NumOnRamps();
  num_off_ = network_.NumOffRamps();
  scale_ = network_.time_step / network_.cell_length;
  capacity_.resize(num_sections_);
  jam_.resize(num_sections_);
  on_of_section_.assign(num_sections_, -1);
  off_of_section_.assign(num_sections_, -1);
  for (int i = 0; i < num_sections_; ++i) {
    capacity_[i] = network_.fd.free_flow_speed * network_.CriticalDensity(i);
    jam_[i] = network_.JamDensity(i);
  }
  for (int j = 0; j < num_on_; ++j) on_of_section_[network_.on_ramp_sections[j]] = j;
  for (int l = 0; l < num_off_; ++l) off_of_section_[network_.off_ramp_sections[l]] = l;
  state_scale_.resize(network_.NumStates());
  row_ratio_.resize(network_.NumStates());
  for (int j = 0; j < network_.NumStates(); ++j) {
    const double lj = network_.Length(j);
    // Uniform lengths give exactly T / l and 1: the paper's case is bit-for-bit unchanged.
    state_scale_[j] = lj == network_.cell_length ? scale_ : network_.time_step / lj;
    row_ratio_[j] = lj == network_.cell_length ? 1.0 : network_.cell_length / lj;
  }
}

ActmModel::ActmModel(Network network, const Eigen::Ref<const Eigen::MatrixXd>& state_matrix)
    : ActmModel(std::move(network)) {
  const int n = num_states();
  if (state_matrix.rows() != n || state_matrix.cols() != n)
    throw InputError("state matrix", "A", fmt::format("a {} x {} matrix", n, n),
                     fmt::format("{} x {}", state_matrix.rows(), state_matrix.cols()));
  if (!state_matrix.allFinite())
    throw InputError("state matrix", "A", "finite entries", "a NaN or infinite entry");
  Eigen::MatrixXd correction = Eigen::MatrixXd::Identity(n, n) - state_matrix;
  if (!correction.isZero(0.0)) linear_part_ = std::move(correction);
}

Eigen::MatrixXd ActmModel::StateMatrix() const {
  const int n = num_states();
  if (linear_part_.size() == 0) return Eigen::MatrixXd::Identity(n, n);
  return Eigen::MatrixXd::Identity(n, n) - linear_part_;
}

void ActmModel::ValidateInputs(const StepInputs& inputs) const {
  const std::string src = "step inputs";
  if (inputs.u.size() != num_inputs())
    throw InputError(src, "u", fmt::format("{} entries (2 + NI + NO)", num_inputs()),
                     std::to_string(inputs.u.size()));
  if (inputs.beta.size() != num_off_)
    throw InputError(src, "beta", fmt::format("{} entries (one per off-ramp)", num_off_),
                     std::to_string(inputs.beta.size()));
  if (inputs.xi.size() != num_on_)
    throw InputError(src, "xi", fmt::format("{} entries (one per on-ramp)", num_on_),
                     std::to_string(inputs.xi.size()));
  for (int k = 0; k < inputs.u.size(); ++k)
    if (!std::isfinite(inputs.u[k]) || inputs.u[k] < 0.0)
      throw InputError(src, fmt::format("u[{}]", k + 1), "a finite flow >= 0 [veh/s]",
                       Num(inputs.u[k]));
  for (int k = 0; k < num_off_; ++k)
    if (!(inputs.beta[k] >= 0.0 && inputs.beta[k] <= 1.0))
      throw InputError(src, fmt::format("beta[{}]", k + 1), "a split ratio in [0, 1]",
                       Num(inputs.beta[k]));
  const double wc = network_.fd.congestion_wave_speed;
  for (int k = 0; k < num_on_; ++k)
    if (!(inputs.xi[k] >= 0.0 && inputs.xi[k] <= wc))
      throw InputError(src, fmt::format("xi[{}]", k + 1),
                       fmt::format("an on-ramp parameter in [0, w_c] = [0, {}] m/s", Num(wc)),
                       Num(inputs.xi[k]));
}

// Paper section II, eqs. (CTM_flow_conservation), (demand functions), (supply
// functions), (on-ramp flow), (ramp inflow outflow); docs/model.md. One pass from
// upstream to downstream; the supply of section i+1 is computed one iteration
// ahead and carried.
void ActmModel::Kernel(const double* x, const StepInputs& inputs, double* flow, double* inflow,
                       double* outflow) const {
  const int nsec = num_sections_;
  const int on_base = nsec;
  const int off_base = nsec + num_on_;
  const double* u = inputs.u.data();
  const double* beta = inputs.beta.data();
  const double* xi = inputs.xi.data();
  const double vf = network_.fd.free_flow_speed;
  const double wc = network_.fd.congestion_wave_speed;
  const double inv_wc = 1.0 / wc;
  const double ramp_cap = vf * network_.fd.critical_density;
  const double ramp_jam = network_.fd.jam_density;
  const double* c = state_scale_.data();
  const double* cap = capacity_.data();
  const double* jam = jam_.data();
  const int* on_of = on_of_section_.data();
  const int* off_of = off_of_section_.data();

  double in = 0.0, out_total = 0.0;
  // Merge flow r_i of the on-ramp j of section i, eq. (on-ramp flow).
  auto merge = [&](int i, int j) {
    const double xij = xi[j];
    return Min3(vf * x[on_base + j], xij * (jam[i] - x[i]), xij * inv_wc * cap[i]);
  };
  double r_cur = on_of[0] >= 0 ? merge(0, on_of[0]) : 0.0;
  // sigma_1 = min(w_c (rho_m - rho_1), v_f rho_c) - r_1, q_0 = min(f_in, sigma_1).
  double q_up = std::min(u[0], std::min(wc * (jam[0] - x[0]), cap[0]) - r_cur);
  in += q_up;
  for (int i = 0; i < nsec; ++i) {
    double r_next = 0.0;
    double sigma_next;
    if (i + 1 < nsec) {
      const int jn = on_of[i + 1];
      if (jn >= 0) r_next = merge(i + 1, jn);
      sigma_next = std::min(wc * (jam[i + 1] - x[i + 1]), cap[i + 1]) - r_next;
    } else {
      sigma_next = u[1];  // f_out replaces sigma_{N+1}
    }
    const double demand = std::min(vf * x[i], cap[i]);
    double out;     // o_i: everything leaving section i
    double q_down;  // q_i: into section i+1
    const int l = off_of[i];
    if (l >= 0) {
      const int s = off_base + l;
      const double b = beta[l];
      // o_i = min(v_f rho_i, v_f rho_c, Scheck_i / beta_i, sigma_{i+1} / (1 - beta_i));
      // a branch with a zero denominator is omitted (docs/model.md, "beta").
      out = demand;
      if (b > 0.0) out = std::min(out, std::min(ramp_cap, wc * (ramp_jam - x[s])) / b);
      if (b < 1.0) out = std::min(out, sigma_next / (1.0 - b));
      q_down = (1.0 - b) * out;
      const double s_flow = b * out;
      const double s_exit = Min3(vf * x[s], ramp_cap, u[2 + num_on_ + l]);
      out_total += s_exit;
      if (flow) flow[s] = c[s] * (s_flow - s_exit);
    } else {
      out = q_down = std::min(demand, sigma_next);
    }
    if (flow) flow[i] = c[i] * (q_up + r_cur - out);
    const int j = on_of[i];
    if (j >= 0) {
      const int s = on_base + j;
      const double r_hat = Min3(wc * (ramp_jam - x[s]), ramp_cap, u[2 + j]);
      in += r_hat;
      if (flow) flow[s] = c[s] * (r_hat - r_cur);
    }
    q_up = q_down;
    r_cur = r_next;
  }
  out_total += q_up;  // q_N leaves the stretch
  *inflow = in;
  *outflow = out_total;
}

void ActmModel::EvaluateF(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                          Eigen::Ref<Eigen::VectorXd> f) const {
  double in, out;
  Kernel(x.data(), inputs, f.data(), &in, &out);
  if (linear_part_.size() != 0) f.noalias() += linear_part_ * x;
}

void ActmModel::Step(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                     Eigen::Ref<Eigen::VectorXd> x_next) const {
  // F = A x + f = A x + flow + (I - A) x = x + flow, whatever A is.
  double in, out;
  Kernel(x.data(), inputs, x_next.data(), &in, &out);
  x_next += x;
}

void ActmModel::Step(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                     Eigen::Ref<Eigen::VectorXd> x_next, double* inflow, double* outflow) const {
  Kernel(x.data(), inputs, x_next.data(), inflow, outflow);
  x_next += x;
}

double ActmModel::NetBoundaryFlow(const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const StepInputs& inputs) const {
  double in, out;
  Kernel(x.data(), inputs, nullptr, &in, &out);
  return in - out;
}

void ActmModel::BoundaryFlows(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                              double* inflow, double* outflow) const {
  Kernel(x.data(), inputs, nullptr, inflow, outflow);
}

void ActmModel::OriginFlows(const Eigen::Ref<const Eigen::VectorXd>& x, const StepInputs& inputs,
                            Eigen::Ref<Eigen::VectorXd> delivered) const {
  // The same expressions as the kernel's q_0 and rhat_j (eqs. 7, 8, 11a).
  const double vf = network_.fd.free_flow_speed, wc = network_.fd.congestion_wave_speed;
  const double ramp_cap = vf * network_.fd.critical_density, ramp_jam = network_.fd.jam_density;
  double r1 = 0.0;
  if (on_of_section_[0] >= 0) {
    const int j = on_of_section_[0];
    const double xij = inputs.xi[j];
    r1 = Min3(vf * x[num_sections_ + j], xij * (jam_[0] - x[0]), xij * (1.0 / wc) * capacity_[0]);
  }
  delivered[0] = std::min(inputs.u[0], std::min(wc * (jam_[0] - x[0]), capacity_[0]) - r1);
  for (int j = 0; j < num_on_; ++j)
    delivered[1 + j] = Min3(wc * (ramp_jam - x[num_sections_ + j]), ramp_cap, inputs.u[2 + j]);
}

// ---------------------------------------------------------------------------
// The min graph

MinGraph ActmModel::BuildMinGraph(const StepInputs& inputs) const {
  ValidateInputs(inputs);
  const Network& net = network_;
  const int nsec = num_sections_;
  const int n = num_states();
  const double vf = net.fd.free_flow_speed;
  const double wc = net.fd.congestion_wave_speed;
  const double ramp_cap = vf * net.fd.critical_density;
  const double ramp_jam = net.fd.jam_density;
  auto on_state = [&](int j) { return nsec + j; };
  auto off_state = [&](int l) { return nsec + num_on_ + l; };

  MinGraph g;
  g.scale = scale_;
  g.linear_part = linear_part_;
  auto add = [&](MinNode node) {
    g.nodes.push_back(std::move(node));
    return g.NumNodes() - 1;
  };
  auto branch = [](BranchKind kind, double constant, std::vector<std::pair<int, double>> xc,
                   std::vector<std::pair<int, double>> nc, std::string desc) {
    Branch b;
    b.kind = kind;
    b.constant = constant;
    b.x_coeffs = std::move(xc);
    b.node_coeffs = std::move(nc);
    b.description = std::move(desc);
    return b;
  };
  auto omitted = [&](BranchKind kind, std::string why) {
    return branch(kind, kInf, {}, {}, "omitted (" + why + ")");
  };

  // S_i = min(v_f rho_c, w_c (rho_m - rho_i)).
  g.section_supply.resize(nsec);
  for (int i = 0; i < nsec; ++i) {
    MinNode node;
    node.name = fmt::format("S_{} (supply of section {})", i + 1, i + 1);
    node.branches.push_back(branch(BranchKind::kCapacity, capacity_[i], {}, {},
                                   fmt::format("v_f rho_c = {}", Num(capacity_[i]))));
    node.branches.push_back(branch(BranchKind::kCongestedSupply, wc * jam_[i], {{i, -wc}}, {},
                                   fmt::format("w_c (rho_m - rho_{})", i + 1)));
    g.section_supply[i] = add(std::move(node));
  }
  // r_j = min(v_f rhohat_j, xi (rho_m - rho_i), (xi / w_c) v_f rho_c).
  g.on_ramp_merge.resize(num_on_);
  for (int j = 0; j < num_on_; ++j) {
    const int i = net.on_ramp_sections[j];
    const double xij = inputs.xi[j];
    MinNode node;
    node.name = fmt::format("r_{} (merge of on-ramp {} into section {})", j + 1, j + 1, i + 1);
    node.branches.push_back(branch(BranchKind::kFreeFlowDemand, 0.0, {{on_state(j), vf}}, {},
                                   fmt::format("v_f rhohat_{}", j + 1)));
    node.branches.push_back(branch(BranchKind::kMergeShare, xij * jam_[i], {{i, -xij}}, {},
                                   fmt::format("xi_{} (rho_m - rho_{})", j + 1, i + 1)));
    node.branches.push_back(branch(BranchKind::kMergeCap, xij / wc * capacity_[i], {}, {},
                                   fmt::format("(xi_{} / w_c) v_f rho_c", j + 1)));
    g.on_ramp_merge[j] = add(std::move(node));
  }
  // Scheck_l = min(v_f rho_c, w_c (rho_m - rhocheck_l)).
  g.off_ramp_supply.resize(num_off_);
  for (int l = 0; l < num_off_; ++l) {
    MinNode node;
    node.name = fmt::format("Scheck_{} (supply of off-ramp {})", l + 1, l + 1);
    node.branches.push_back(branch(BranchKind::kCapacity, ramp_cap, {}, {}, "v_f rho_c"));
    node.branches.push_back(branch(BranchKind::kCongestedSupply, wc * ramp_jam,
                                   {{off_state(l), -wc}}, {},
                                   fmt::format("w_c (rho_m - rhocheck_{})", l + 1)));
    g.off_ramp_supply[l] = add(std::move(node));
  }
  // sigma_i as node coefficients: S_i - r_i.
  auto sigma_coeffs = [&](int i, double factor) {
    std::vector<std::pair<int, double>> nc = {{g.section_supply[i], factor}};
    const int j = on_of_section_[i];
    if (j >= 0) nc.push_back({g.on_ramp_merge[j], -factor});
    return nc;
  };
  // q_0 = min(f_in, sigma_1).
  {
    MinNode node;
    node.name = "q_0 (inflow into section 1)";
    node.branches.push_back(branch(BranchKind::kInput, inputs.u[0], {}, {}, std::string("f_in")));
    node.branches.push_back(branch(BranchKind::kDownstreamSupply, 0.0, {}, sigma_coeffs(0, 1.0),
                                   on_of_section_[0] >= 0 ? "S_1 - r_1" : "S_1"));
    g.inflow = add(std::move(node));
  }
  // o_i = min(v_f rho_i, v_f rho_c, Scheck_i / beta_i, sigma_{i+1} / (1 - beta_i)).
  g.section_outflow.resize(nsec);
  for (int i = 0; i < nsec; ++i) {
    const int l = off_of_section_[i];
    const double b = l >= 0 ? inputs.beta[l] : 0.0;
    MinNode node;
    node.name = fmt::format("o_{} (outflow of section {})", i + 1, i + 1);
    node.branches.push_back(
        branch(BranchKind::kFreeFlowDemand, 0.0, {{i, vf}}, {}, fmt::format("v_f rho_{}", i + 1)));
    node.branches.push_back(branch(BranchKind::kCapacity, capacity_[i], {}, {},
                                   fmt::format("v_f rho_c = {}", Num(capacity_[i]))));
    if (l >= 0) {
      if (b > 0.0)
        node.branches.push_back(branch(BranchKind::kDownstreamSupply, 0.0, {},
                                       {{g.off_ramp_supply[l], 1.0 / b}},
                                       fmt::format("Scheck_{} / beta_{}", l + 1, l + 1)));
      else
        node.branches.push_back(omitted(BranchKind::kDownstreamSupply, "beta = 0"));
    }
    const double inv = 1.0 / (1.0 - b);
    const bool exits_all = l >= 0 && b >= 1.0;
    if (exits_all) {
      node.branches.push_back(
          omitted(i + 1 < nsec ? BranchKind::kDownstreamSupply : BranchKind::kInput, "beta = 1"));
    } else if (i + 1 < nsec) {
      std::string desc = on_of_section_[i + 1] >= 0
                             ? fmt::format("S_{} - r_{}", i + 2, on_of_section_[i + 1] + 1)
                             : fmt::format("S_{}", i + 2);
      if (l >= 0) desc = "(" + desc + fmt::format(") / (1 - beta_{})", l + 1);
      node.branches.push_back(
          branch(BranchKind::kDownstreamSupply, 0.0, {}, sigma_coeffs(i + 1, inv), desc));
    } else {
      node.branches.push_back(
          branch(BranchKind::kInput, inputs.u[1] * inv, {}, {},
                 l >= 0 ? fmt::format("f_out / (1 - beta_{})", l + 1) : std::string("f_out")));
    }
    g.section_outflow[i] = add(std::move(node));
  }
  // rhat_j = min(fhat_j, v_f rho_c, w_c (rho_m - rhohat_j)).
  g.on_ramp_inflow.resize(num_on_);
  for (int j = 0; j < num_on_; ++j) {
    MinNode node;
    node.name = fmt::format("rhat_{} (inflow into on-ramp {})", j + 1, j + 1);
    node.branches.push_back(
        branch(BranchKind::kInput, inputs.u[2 + j], {}, {}, fmt::format("fhat_{}", j + 1)));
    node.branches.push_back(branch(BranchKind::kCapacity, ramp_cap, {}, {}, "v_f rho_c"));
    node.branches.push_back(branch(BranchKind::kCongestedSupply, wc * ramp_jam,
                                   {{on_state(j), -wc}}, {},
                                   fmt::format("w_c (rho_m - rhohat_{})", j + 1)));
    g.on_ramp_inflow[j] = add(std::move(node));
  }
  // scheck_l = min(v_f rhocheck_l, v_f rho_c, fcheck_l).
  g.off_ramp_outflow.resize(num_off_);
  for (int l = 0; l < num_off_; ++l) {
    const double fc = inputs.u[2 + num_on_ + l];
    MinNode node;
    node.name = fmt::format("scheck_{} (outflow of off-ramp {})", l + 1, l + 1);
    node.branches.push_back(branch(BranchKind::kFreeFlowDemand, 0.0, {{off_state(l), vf}}, {},
                                   fmt::format("v_f rhocheck_{}", l + 1)));
    node.branches.push_back(branch(BranchKind::kCapacity, ramp_cap, {}, {}, "v_f rho_c"));
    node.branches.push_back(
        branch(BranchKind::kInput, fc, {}, {}, fmt::format("fcheck_{}", l + 1)));
    g.off_ramp_outflow[l] = add(std::move(node));
  }

  // f = (T / l) output v.
  g.output = Eigen::MatrixXd::Zero(n, g.NumNodes());
  for (int i = 0; i < nsec; ++i) {
    if (i == 0) {
      g.output(0, g.inflow) += 1.0;
    } else {
      const int lu = off_of_section_[i - 1];
      g.output(i, g.section_outflow[i - 1]) += lu >= 0 ? 1.0 - inputs.beta[lu] : 1.0;
    }
    g.output(i, g.section_outflow[i]) -= 1.0;
    const int j = on_of_section_[i];
    if (j >= 0) g.output(i, g.on_ramp_merge[j]) += 1.0;
  }
  for (int j = 0; j < num_on_; ++j) {
    g.output(on_state(j), g.on_ramp_inflow[j]) += 1.0;
    g.output(on_state(j), g.on_ramp_merge[j]) -= 1.0;
  }
  for (int l = 0; l < num_off_; ++l) {
    const int i = net.off_ramp_sections[l];
    g.output(off_state(l), g.section_outflow[i]) += inputs.beta[l];
    g.output(off_state(l), g.off_ramp_outflow[l]) -= 1.0;
  }
  // Per-cell lengths: row j of f is (T / l_j) (...) = (T / l) (l / l_j) (...).
  if (!network_.UniformLengths())
    for (int j = 0; j < n; ++j) g.output.row(j) *= row_ratio_[j];
  for (int k = 0; k < g.NumNodes(); ++k) g.nodes[k].free_flow_branch = 0;
  return g;
}

// Refreshes what depends on the inputs, in the same layout as BuildMinGraph.
void ActmModel::UpdateMinGraph(const StepInputs& inputs, MinGraph* g) const {
  ValidateInputs(inputs);
  const int nsec = num_sections_;
  if (g->NumNodes() != 2 * nsec + 2 * num_on_ + 2 * num_off_ + 1 ||
      static_cast<int>(g->section_outflow.size()) != nsec || g->output.rows() != num_states())
    throw InputError("min graph", "graph", "a graph built by BuildMinGraph for this network",
                     "a graph of another shape");
  const double wc = network_.fd.congestion_wave_speed;
  for (int j = 0; j < num_on_; ++j) {
    const int i = network_.on_ramp_sections[j];
    const double xij = inputs.xi[j];
    MinNode& node = g->nodes[g->on_ramp_merge[j]];
    node.branches[1].constant = xij * jam_[i];
    node.branches[1].x_coeffs[0].second = -xij;
    node.branches[2].constant = xij / wc * capacity_[i];
  }
  g->nodes[g->inflow].branches[0].constant = inputs.u[0];
  for (int i = 0; i < nsec; ++i) {
    const int l = off_of_section_[i];
    const double b = l >= 0 ? inputs.beta[l] : 0.0;
    MinNode& node = g->nodes[g->section_outflow[i]];
    if (l >= 0) {
      Branch& ramp = node.branches[2];
      const bool was_omitted = ramp.constant == kInf;
      if (b > 0.0) {
        ramp.constant = 0.0;
        ramp.node_coeffs.assign(1, {g->off_ramp_supply[l], 1.0 / b});
        if (was_omitted) ramp.description = fmt::format("Scheck_{} / beta_{}", l + 1, l + 1);
      } else {
        ramp.constant = kInf;
        ramp.node_coeffs.clear();
        if (!was_omitted) ramp.description = "omitted (beta = 0)";
      }
    }
    Branch& down = node.branches.back();
    const double inv = 1.0 / (1.0 - b);
    const bool down_was_omitted = down.constant == kInf;
    if (l >= 0 && b >= 1.0) {
      down.constant = kInf;
      down.node_coeffs.clear();
      if (!down_was_omitted) down.description = "omitted (beta = 1)";
    } else if (i + 1 < nsec) {
      down.constant = 0.0;
      down.node_coeffs.resize(on_of_section_[i + 1] >= 0 ? 2 : 1);
      down.node_coeffs[0] = {g->section_supply[i + 1], inv};
      if (on_of_section_[i + 1] >= 0)
        down.node_coeffs[1] = {g->on_ramp_merge[on_of_section_[i + 1]], -inv};
      if (down_was_omitted) {
        const std::string base = on_of_section_[i + 1] >= 0
                                     ? fmt::format("S_{} - r_{}", i + 2, on_of_section_[i + 1] + 1)
                                     : fmt::format("S_{}", i + 2);
        down.description = l >= 0 ? "(" + base + fmt::format(") / (1 - beta_{})", l + 1) : base;
      }
    } else {
      down.constant = inputs.u[1] * inv;
      down.node_coeffs.clear();
      if (down_was_omitted)
        down.description = l >= 0 ? fmt::format("f_out / (1 - beta_{})", l + 1) : "f_out";
    }
    if (i + 1 < nsec)
      g->output(i + 1, g->section_outflow[i]) = (l >= 0 ? 1.0 - b : 1.0) * row_ratio_[i + 1];
    if (l >= 0) {
      const int s = network_.OffRampStateIndex(l);
      g->output(s, g->section_outflow[i]) = b * row_ratio_[s];
    }
  }
  for (int j = 0; j < num_on_; ++j)
    g->nodes[g->on_ramp_inflow[j]].branches[0].constant = inputs.u[2 + j];
  for (int l = 0; l < num_off_; ++l)
    g->nodes[g->off_ramp_outflow[l]].branches[2].constant = inputs.u[2 + num_on_ + l];
}

namespace {

double BranchValue(const Branch& b, const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::VectorXd& v) {
  if (b.constant == kInf) return kInf;
  double value = b.constant;
  for (const auto& [k, c] : b.x_coeffs) value += c * x[k];
  for (const auto& [k, c] : b.node_coeffs) value += c * v[k];
  return value;
}

// Affine forms of every node with the regime's branches: v = a + G x.
void NodeAffine(const MinGraph& g, const Regime& regime, int n, Eigen::VectorXd* a,
                Eigen::MatrixXd* gm) {
  const int nn = g.NumNodes();
  if (static_cast<int>(regime.active.size()) != nn)
    throw InputError("regime", "active", fmt::format("{} entries (one per node)", nn),
                     std::to_string(regime.active.size()));
  a->setZero(nn);
  gm->setZero(nn, n);
  for (int j = 0; j < nn; ++j) {
    const int b = regime.active[j];
    const MinNode& node = g.nodes[j];
    if (b < 0 || b >= static_cast<int>(node.branches.size()))
      throw InputError(
          "regime", fmt::format("active[{}]", j + 1),
          fmt::format("a branch index in 0..{} for node {}", node.branches.size() - 1, node.name),
          std::to_string(b));
    const Branch& br = node.branches[b];
    if (br.constant == kInf)
      throw InputError("regime", fmt::format("active[{}]", j + 1), "a branch that is not omitted",
                       br.description + " of " + node.name);
    (*a)[j] = br.constant;
    for (const auto& [k, c] : br.x_coeffs) (*gm)(j, k) += c;
    for (const auto& [k, c] : br.node_coeffs) {
      (*a)[j] += c * (*a)[k];
      gm->row(j) += c * gm->row(k);
    }
  }
}

}  // namespace

void MinGraph::EvaluateNodes(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* values,
                             Regime* active) const {
  const int nn = NumNodes();
  values->resize(nn);
  if (active) active->active.assign(nn, 0);
  for (int j = 0; j < nn; ++j) {
    const MinNode& node = nodes[j];
    double best = kInf;
    int best_b = 0;
    for (int b = 0; b < static_cast<int>(node.branches.size()); ++b) {
      const double value = BranchValue(node.branches[b], x, *values);
      if (value < best) {
        best = value;
        best_b = b;
      }
    }
    (*values)[j] = best;
    if (active) active->active[j] = best_b;
  }
}

Eigen::VectorXd MinGraph::EvaluateF(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  Eigen::VectorXd v;
  EvaluateNodes(x, &v);
  Eigen::VectorXd f = scale * (output * v);
  if (linear_part.size() != 0) f += linear_part * x;
  return f;
}

Eigen::MatrixXd MinGraph::Jacobian(const Regime& regime) const {
  const int n = static_cast<int>(output.rows());
  Eigen::VectorXd a;
  Eigen::MatrixXd gm;
  NodeAffine(*this, regime, n, &a, &gm);
  Eigen::MatrixXd j = scale * (output * gm);
  if (linear_part.size() != 0) j += linear_part;
  return j;
}

RegimeAffine MinGraph::Affine(const Regime& regime) const {
  const int n = static_cast<int>(output.rows());
  Eigen::VectorXd a;
  Eigen::MatrixXd gm;
  NodeAffine(*this, regime, n, &a, &gm);
  RegimeAffine out;
  out.jacobian = scale * (output * gm);
  if (linear_part.size() != 0) out.jacobian += linear_part;
  out.offset = scale * (output * a);
  // Rows: (active branch) - (branch b) <= 0, with node references replaced by the
  // regime's affine forms of the earlier nodes.
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> bounds;
  for (int j = 0; j < NumNodes(); ++j) {
    const MinNode& node = nodes[j];
    for (int b = 0; b < static_cast<int>(node.branches.size()); ++b) {
      if (b == regime.active[j]) continue;
      const Branch& br = node.branches[b];
      if (br.constant == kInf) continue;  // omitted: never smaller
      Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
      double constant = br.constant;
      for (const auto& [k, c] : br.x_coeffs) grad[k] += c;
      for (const auto& [k, c] : br.node_coeffs) {
        constant += c * a[k];
        grad += c * gm.row(k).transpose();
      }
      rows.push_back(gm.row(j).transpose() - grad);
      bounds.push_back(constant - a[j]);
      out.row_node_branch.push_back({j, b});
    }
  }
  out.inequalities.resize(static_cast<int>(rows.size()), n);
  out.bounds.resize(static_cast<int>(rows.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    out.inequalities.row(static_cast<int>(r)) = rows[r].transpose();
    out.bounds[static_cast<int>(r)] = bounds[r];
  }
  return out;
}

Regime ActmModel::ActiveRegime(const Eigen::Ref<const Eigen::VectorXd>& x,
                               const StepInputs& inputs) const {
  const MinGraph g = BuildMinGraph(inputs);
  Eigen::VectorXd v;
  Regime regime;
  g.EvaluateNodes(x, &v, &regime);
  return regime;
}

Eigen::MatrixXd ActmModel::Jacobian(const Eigen::Ref<const Eigen::VectorXd>& x,
                                    const StepInputs& inputs, Regime* active) const {
  const MinGraph g = BuildMinGraph(inputs);
  Eigen::VectorXd v;
  Regime regime;
  g.EvaluateNodes(x, &v, &regime);
  Eigen::MatrixXd j = g.Jacobian(regime);
  if (active) *active = std::move(regime);
  return j;
}

RegimeAffine ActmModel::Affine(const Regime& regime, const StepInputs& inputs) const {
  return BuildMinGraph(inputs).Affine(regime);
}

// ---------------------------------------------------------------------------
// Regions and the Jacobian enclosure

Region ActmModel::FullRegion() const {
  Region r;
  r.name = "full";
  r.lower = Eigen::VectorXd::Zero(num_states());
  r.upper = network_.JamDensities();
  return r;
}

Region ActmModel::UncongestedRegion(const StepInputs& inputs) const {
  const MinGraph g = BuildMinGraph(inputs);
  Region r;
  r.name = "uncongested";
  r.lower = Eigen::VectorXd::Zero(num_states());
  r.upper = network_.CriticalDensities();
  r.allowed.resize(g.NumNodes());
  for (int j = 0; j < g.NumNodes(); ++j) {
    r.allowed[j].assign(g.nodes[j].branches.size(), false);
    r.allowed[j][g.nodes[j].free_flow_branch] = true;
  }
  return r;
}

namespace {

void CheckRegion(const Region& region, const MinGraph& g, int n) {
  const std::string src = "region '" + region.name + "'";
  if (region.lower.size() != n || region.upper.size() != n)
    throw InputError(src, "lower/upper", fmt::format("boxes of size {}", n),
                     fmt::format("{} and {}", region.lower.size(), region.upper.size()));
  for (int k = 0; k < n; ++k)
    if (!(region.lower[k] <= region.upper[k]) || !std::isfinite(region.lower[k]) ||
        !std::isfinite(region.upper[k]))
      throw InputError(src, fmt::format("box[{}]", k + 1), "finite lower <= upper",
                       fmt::format("[{}, {}]", Num(region.lower[k]), Num(region.upper[k])));
  if (!region.allowed.empty()) {
    if (static_cast<int>(region.allowed.size()) != g.NumNodes())
      throw InputError(src, "allowed", fmt::format("{} rows (one per node)", g.NumNodes()),
                       std::to_string(region.allowed.size()));
    for (int j = 0; j < g.NumNodes(); ++j)
      if (region.allowed[j].size() != g.nodes[j].branches.size())
        throw InputError(
            src, fmt::format("allowed[{}]", j + 1),
            fmt::format("{} entries (branches of {})", g.nodes[j].branches.size(), g.nodes[j].name),
            std::to_string(region.allowed[j].size()));
  }
}

struct Interval {
  double lo = 0.0, hi = 0.0;
};
Interval Scale(Interval a, double c) {
  return c >= 0.0 ? Interval{c * a.lo, c * a.hi} : Interval{c * a.hi, c * a.lo};
}
using SparseIntervalVector = std::map<int, Interval>;

}  // namespace

bool ActmModel::InRegion(const Region& region, const Eigen::Ref<const Eigen::VectorXd>& x,
                         const StepInputs& inputs) const {
  const MinGraph g = BuildMinGraph(inputs);
  CheckRegion(region, g, num_states());
  for (int k = 0; k < num_states(); ++k)
    if (x[k] < region.lower[k] || x[k] > region.upper[k]) return false;
  if (region.allowed.empty()) return true;
  Eigen::VectorXd v;
  Regime regime;
  g.EvaluateNodes(x, &v, &regime);
  for (int j = 0; j < g.NumNodes(); ++j)
    if (!region.allowed[j][regime.active[j]]) return false;
  return true;
}

// Interval propagation through the min graph (docs/model.md, "enclosure"): node
// values as intervals over the box; a branch is possibly active when its lower
// bound is <= the smallest upper bound of the other branches and the region allows
// it; a node's gradient lies in the hull of its possibly-active branch gradients.
JacobianEnclosure ActmModel::EncloseJacobian(const Region& region, const StepInputs& inputs) const {
  const MinGraph g = BuildMinGraph(inputs);
  const int n = num_states();
  CheckRegion(region, g, n);
  const int nn = g.NumNodes();
  std::vector<Interval> value(nn);
  std::vector<SparseIntervalVector> grad(nn);
  JacobianEnclosure out;
  out.possibly_active.resize(nn);
  for (int j = 0; j < nn; ++j) {
    const MinNode& node = g.nodes[j];
    const int nb = static_cast<int>(node.branches.size());
    std::vector<Interval> bv(nb);
    for (int b = 0; b < nb; ++b) {
      const Branch& br = node.branches[b];
      if (br.constant == kInf) {
        bv[b] = {kInf, kInf};
        continue;
      }
      Interval iv{br.constant, br.constant};
      for (const auto& [k, c] : br.x_coeffs) {
        const Interval t = Scale({region.lower[k], region.upper[k]}, c);
        iv.lo += t.lo;
        iv.hi += t.hi;
      }
      for (const auto& [k, c] : br.node_coeffs) {
        const Interval t = Scale(value[k], c);
        iv.lo += t.lo;
        iv.hi += t.hi;
      }
      bv[b] = iv;
    }
    out.possibly_active[j].assign(nb, false);
    Interval node_value{kInf, kInf};
    for (int b = 0; b < nb; ++b) node_value.hi = std::min(node_value.hi, bv[b].hi);
    bool any = false;
    for (int b = 0; b < nb; ++b) {
      if (bv[b].lo == kInf) continue;
      if (!region.allowed.empty() && !region.allowed[j][b]) continue;
      double others = kInf;
      for (int c = 0; c < nb; ++c)
        if (c != b) others = std::min(others, bv[c].hi);
      // A relative slack of 1e-12 keeps rounding from excluding a branch that can tie.
      const double slack = 1e-12 * std::max(1.0, std::abs(others == kInf ? 0.0 : others));
      if (bv[b].lo <= others + slack) {
        out.possibly_active[j][b] = true;
        any = true;
        node_value.lo = std::min(node_value.lo, bv[b].lo);
      }
    }
    if (!any) {
      out.region_empty = true;
      break;
    }
    value[j] = node_value;
    // Gradient hull over the possibly-active branches (a missing entry is 0).
    bool first = true;
    SparseIntervalVector hull;
    for (int b = 0; b < nb; ++b) {
      if (!out.possibly_active[j][b]) continue;
      const Branch& br = node.branches[b];
      SparseIntervalVector gb;
      for (const auto& [k, c] : br.x_coeffs) {
        Interval& e = gb[k];
        e.lo += c;
        e.hi += c;
      }
      for (const auto& [k, c] : br.node_coeffs)
        for (const auto& [idx, iv] : grad[k]) {
          const Interval t = Scale(iv, c);
          Interval& e = gb[idx];
          e.lo += t.lo;
          e.hi += t.hi;
        }
      if (first) {
        hull = std::move(gb);
        first = false;
        continue;
      }
      for (auto& [idx, e] : hull) {
        auto it = gb.find(idx);
        const Interval o = it == gb.end() ? Interval{0.0, 0.0} : it->second;
        e.lo = std::min(e.lo, o.lo);
        e.hi = std::max(e.hi, o.hi);
      }
      for (const auto& [idx, o] : gb)
        if (!hull.count(idx)) hull[idx] = {std::min(0.0, o.lo), std::max(0.0, o.hi)};
    }
    grad[j] = std::move(hull);
  }
  out.lower = Eigen::MatrixXd::Zero(n, n);
  out.upper = Eigen::MatrixXd::Zero(n, n);
  if (out.region_empty) return out;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < nn; ++j) {
      const double c = g.scale * g.output(i, j);
      if (c == 0.0) continue;
      for (const auto& [idx, iv] : grad[j]) {
        const Interval t = Scale(iv, c);
        out.lower(i, idx) += t.lo;
        out.upper(i, idx) += t.hi;
      }
    }
  if (g.linear_part.size() != 0) {
    out.lower += g.linear_part;
    out.upper += g.linear_part;
  }
  // Outward rounding: a relative 1e-12 covers the floating-point error of the sums.
  out.lower -= 1e-12 * out.lower.cwiseAbs();
  out.upper += 1e-12 * out.upper.cwiseAbs();
  return out;
}

}  // namespace rampart::model
