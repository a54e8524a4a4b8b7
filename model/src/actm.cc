// The ACTM of the seed paper, section II (docs/model.md): network checks, the
// hand-written flow kernel. The min graph and regimes are in min_graph.cc, regions and the
// Jacobian enclosure in enclosure.cc.
#include "rampart/model/actm.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "actm_detail.h"
#include "rampart/model/input_error.h"
#include "rampart/io/enum_names.h"

namespace rampart::model {
namespace {

using actm_detail::kInf;
using actm_detail::Num;

bool IsSortedUnique(const std::vector<int>& v) {
  for (size_t k = 1; k < v.size(); ++k)
    if (v[k] <= v[k - 1]) return false;
  return true;
}

inline double Min3(double a, double b, double c) { return std::min(a, std::min(b, c)); }

}  // namespace

constexpr io::EnumName<BranchKind> kBranchKindNames[] = {
    {BranchKind::kFreeFlowDemand, "free-flow demand"}, {BranchKind::kCapacity, "capacity"},
    {BranchKind::kCongestedSupply, "congested supply"}, {BranchKind::kDownstreamSupply, "downstream supply"},
    {BranchKind::kInput, "input"}, {BranchKind::kMergeShare, "merge share"},
    {BranchKind::kMergeCap, "merge cap"}};

std::string ToString(BranchKind kind) { return io::NameOf(kind, kBranchKindNames); }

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

double Network::SectionCapacity(int section) const {
  return capacities.empty() ? fd.free_flow_speed * CriticalDensity(section) : capacities[section];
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
  // Per-cell capacities: at most the lane-scaled triangle's v_f rho_c (a larger one would
  // never be reached: demand and supply meet below it), so the diagram is a trapezoid.
  if (!capacities.empty()) {
    if (static_cast<int>(capacities.size()) != num_sections)
      throw InputError(source, "capacity_veh_per_s",
                       fmt::format("an array of {} capacities (one per section)", num_sections),
                       fmt::format("{} entries", capacities.size()));
    for (int i = 0; i < num_sections; ++i) {
      const double top = fd.free_flow_speed * CriticalDensity(i);
      if (!std::isfinite(capacities[i]) || capacities[i] <= 0.0 || capacities[i] > top)
        throw InputError(
            source, fmt::format("capacity_veh_per_s[{}]", i + 1),
            fmt::format("a capacity in (0, lanes v_f rho_c] = (0, {}] veh/s", Num(top)),
            Num(capacities[i]));
    }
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
    capacity_[i] = network_.SectionCapacity(i);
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

}  // namespace rampart::model
