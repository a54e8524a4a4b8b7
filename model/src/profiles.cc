// Input profiles: the seeded generator and CSV reading/writing (profiles.h).
#include "rampart/model/profiles.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "rampart/io/csv.h"
#include "rampart/model/input_error.h"
#include "rampart/model/random.h"
#include "rampart/model/limits.h"

namespace rampart::model {

void InputProfile::Get(int k, StepInputs* out) const {
  out->u = u.col(k);
  out->beta = beta.col(k);
  out->xi = xi.col(k);
}

StepInputs InputProfile::At(int k) const {
  StepInputs s;
  Get(k, &s);
  return s;
}

void InputProfile::Validate(const Network& network, const std::string& source) const {
  const int steps = NumSteps();
  const std::vector<std::string> names = InputProfileColumns(network);
  if (u.rows() != network.NumInputs() || beta.rows() != network.NumOffRamps() ||
      xi.rows() != network.NumOnRamps() || beta.cols() != steps || xi.cols() != steps)
    throw InputError(source, "inputs",
                     fmt::format("{} input, {} split-ratio and {} xi rows of equal length",
                                 network.NumInputs(), network.NumOffRamps(), network.NumOnRamps()),
                     fmt::format("{} x {}, {} x {}, {} x {}", u.rows(), u.cols(), beta.rows(),
                                 beta.cols(), xi.rows(), xi.cols()));
  const double wc = network.fd.congestion_wave_speed;
  for (int k = 0; k < steps; ++k) {
    for (int r = 0; r < u.rows(); ++r)
      if (!std::isfinite(u(r, k)) || u(r, k) < 0.0 || u(r, k) > kMaxFlowVehPerSecond)
        throw InputError(source, fmt::format("{} (step {})", names[2 + r], k + 1),
                         fmt::format("a finite flow >= 0 and <= {} veh/s (the flow limit)", kMaxFlowVehPerSecond),
                         fmt::format("{}", u(r, k)));
    for (int r = 0; r < beta.rows(); ++r)
      if (!(beta(r, k) >= 0.0 && beta(r, k) <= 1.0))
        throw InputError(source, fmt::format("beta_{} (step {})", r + 1, k + 1),
                         "a split ratio in [0, 1]", fmt::format("{}", beta(r, k)));
    for (int r = 0; r < xi.rows(); ++r)
      if (!(xi(r, k) >= 0.0 && xi(r, k) <= wc))
        throw InputError(source, fmt::format("xi_{} (step {})", r + 1, k + 1),
                         fmt::format("an on-ramp parameter in [0, w_c] = [0, {}] m/s", wc),
                         fmt::format("{}", xi(r, k)));
  }
}

bool ProfileGeneratorSpec::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!nonneg(mainline_demand_veh_per_s)) return fail("mainline_demand_veh_per_s must be >= 0");
  if (!nonneg(on_ramp_demand_veh_per_s)) return fail("on_ramp_demand_veh_per_s must be >= 0");
  if (!nonneg(off_ramp_exit_capacity_veh_per_s))
    return fail("off_ramp_exit_capacity_veh_per_s must be >= 0");
  if (!std::isfinite(downstream_capacity_veh_per_s))
    return fail("downstream_capacity_veh_per_s must be finite");
  if (!nonneg(relative_variation)) return fail("relative_variation must be >= 0");
  if (!(std::isfinite(correlation_time_seconds) && correlation_time_seconds > 0.0))
    return fail("correlation_time_s must be > 0");
  for (size_t k = 0; k < bottlenecks.size(); ++k) {
    const auto& b = bottlenecks[k];
    if (!(std::isfinite(b.start_seconds) && std::isfinite(b.end_seconds) &&
          b.start_seconds <= b.end_seconds))
      return fail(fmt::format("bottlenecks[{}]: need finite start_s <= end_s", k + 1));
    if (!nonneg(b.capacity_veh_per_s))
      return fail(
          fmt::format("bottlenecks[{}]: downstream_capacity_veh_per_s must be >= 0", k + 1));
  }
  for (size_t k = 0; k < demand_peaks.size(); ++k) {
    const auto& d = demand_peaks[k];
    if (!(std::isfinite(d.start_seconds) && std::isfinite(d.end_seconds) &&
          d.start_seconds <= d.end_seconds))
      return fail(fmt::format("demand_peaks[{}]: need finite start_s <= end_s", k + 1));
    if (!nonneg(d.factor)) return fail(fmt::format("demand_peaks[{}]: factor must be >= 0", k + 1));
  }
  return true;
}

InputProfile GenerateInputProfile(const Network& network, const ProfileGeneratorSpec& spec,
                                  const Eigen::VectorXd& beta, const Eigen::VectorXd& xi, int steps,
                                  std::uint64_t seed) {
  std::string error;
  if (!spec.IsValid(&error)) throw InputError("input generator", "inputs.generator", error);
  if (steps < 0) throw InputError("input generator", "steps", "steps >= 0", std::to_string(steps));
  const int m = network.NumInputs(), ni = network.NumOnRamps(), no = network.NumOffRamps();
  const double cap_ramp = network.fd.Capacity();
  // A per-cell capacity (Network::capacities) scales the boundary flows of its cell.
  const bool per_cell = !network.capacities.empty();
  const double cap_first =
      per_cell ? network.capacities.front() : network.Lanes(0) * network.fd.Capacity();
  const double cap_last = per_cell
                              ? network.capacities.back()
                              : network.Lanes(network.num_sections - 1) * network.fd.Capacity();
  const double downstream =
      spec.downstream_capacity_veh_per_s < 0.0 ? cap_last : spec.downstream_capacity_veh_per_s;
  InputProfile p;
  p.u.resize(m, steps);
  p.beta = beta.replicate(1, steps);
  p.xi = xi.replicate(1, steps);
  Random random(DeriveSeed(seed, 1));
  const double a = std::exp(-network.time_step / spec.correlation_time_seconds);
  const double b = std::sqrt(1.0 - a * a);
  Eigen::VectorXd z(m);
  for (int r = 0; r < m; ++r) z[r] = random.Normal();  // stationary start
  for (int k = 0; k < steps; ++k) {
    const double t = k * network.time_step;
    double factor = 1.0;
    for (const auto& d : spec.demand_peaks)
      if (t >= d.start_seconds && t < d.end_seconds) factor *= d.factor;
    double exit = downstream;
    for (const auto& e : spec.bottlenecks)
      if (t >= e.start_seconds && t < e.end_seconds) exit = std::min(exit, e.capacity_veh_per_s);
    auto value = [&](int r, double mean, double cap) {
      return std::clamp(mean * (1.0 + spec.relative_variation * z[r]), 0.0, cap);
    };
    p.u(0, k) = value(0, factor * spec.mainline_demand_veh_per_s, cap_first);
    p.u(1, k) = exit;  // the exit capacity is not randomised: episodes are explicit
    for (int j = 0; j < ni; ++j)
      p.u(2 + j, k) = value(2 + j, factor * spec.on_ramp_demand_veh_per_s, cap_ramp);
    for (int l = 0; l < no; ++l)
      p.u(2 + ni + l, k) = value(2 + ni + l, spec.off_ramp_exit_capacity_veh_per_s, cap_ramp);
    for (int r = 0; r < m; ++r) z[r] = a * z[r] + b * random.Normal();
  }
  return p;
}

std::vector<std::string> InputProfileColumns(const Network& network) {
  std::vector<std::string> c = {"step", "time_s", "f_in", "f_out"};
  for (int j = 0; j < network.NumOnRamps(); ++j) c.push_back(fmt::format("fhat_{}", j + 1));
  for (int l = 0; l < network.NumOffRamps(); ++l) c.push_back(fmt::format("fcheck_{}", l + 1));
  for (int l = 0; l < network.NumOffRamps(); ++l) c.push_back(fmt::format("beta_{}", l + 1));
  for (int j = 0; j < network.NumOnRamps(); ++j) c.push_back(fmt::format("xi_{}", j + 1));
  return c;
}

std::string InputProfileToCsv(const Network& network, const InputProfile& profile) {
  std::vector<std::string> cols = InputProfileColumns(network);
  // Without xi rows the xi_j columns are left out: the reader then takes the scenario's.
  if (profile.xi.rows() == 0) cols.resize(cols.size() - network.NumOnRamps());
  std::string out;
  for (size_t c = 0; c < cols.size(); ++c) out += (c ? "," : "") + cols[c];
  out += '\n';
  for (int k = 0; k < profile.NumSteps(); ++k) {
    out += fmt::format("{},{:.17g}", k, k * network.time_step);
    for (int r = 0; r < profile.u.rows(); ++r) out += fmt::format(",{:.17g}", profile.u(r, k));
    for (int r = 0; r < profile.beta.rows(); ++r)
      out += fmt::format(",{:.17g}", profile.beta(r, k));
    for (int r = 0; r < profile.xi.rows(); ++r) out += fmt::format(",{:.17g}", profile.xi(r, k));
    out += '\n';
  }
  return out;
}

namespace {

InputProfile InputProfileFromTable(const io::CsvTable& t, const std::string& path, const Network& network,
                                   int steps, const Eigen::VectorXd& beta, const Eigen::VectorXd& xi) {
  const std::vector<std::string> known = InputProfileColumns(network);
  for (size_t c = 0; c < t.header.size(); ++c) {
    if (std::find(known.begin(), known.end(), t.header[c]) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(path, "header", "columns among " + list,
                       fmt::format("unknown column '{}' (column {})", t.header[c], c + 1));
    }
  }
  for (size_t c = 2; c < static_cast<size_t>(4 + network.NumOnRamps() + network.NumOffRamps()); ++c)
    if (t.Column(known[c]) < 0)
      throw InputError(path, "header", fmt::format("a column '{}'", known[c]), "no such column");
  if (static_cast<int>(t.rows.size()) < steps)
    throw InputError(path, "rows", fmt::format("at least {} data rows (one per step)", steps),
                     std::to_string(t.rows.size()));
  // The time columns of every time series (io::RowSteps): row r is step r.
  io::TimeColumnRules rules;
  rules.period_s = network.time_step;
  rules.consecutive = true;
  io::RowSteps(t, rules);
  // Flows in veh/s (default) or veh/h, from a "# units:" line.
  auto flow_factor = [&](const std::string& name) {
    const auto u = t.units.find(name);
    if (u == t.units.end() || u->second == "veh/s") return 1.0;
    if (u->second == "veh/h") return 1.0 / 3600.0;
    throw InputError(path, fmt::format("units of '{}'", name), "veh/s or veh/h", "'" + u->second + "'");
  };
  auto number = [&](int row, int column) {
    const double v = t.Number(row, column);
    if (!std::isfinite(v))
      throw InputError(path, fmt::format("{} (line {})", t.header[column], t.line_numbers[row]),
                       fmt::format("a finite number for {} (step {})", t.header[column], row + 1),
                       "'" + t.rows[row][column] + "'");
    return v;
  };
  InputProfile p;
  const int ni = network.NumOnRamps(), no = network.NumOffRamps();
  p.u.resize(network.NumInputs(), steps);
  p.beta = beta.replicate(1, steps);
  p.xi = xi.replicate(1, steps);
  for (int r = 0; r < p.u.rows(); ++r) {
    const std::string& name = known[2 + r];
    const int c = t.Column(name);
    const double factor = flow_factor(name);
    for (int k = 0; k < steps; ++k) p.u(r, k) = number(k, c) * factor;
  }
  for (int l = 0; l < no; ++l) {
    const int c = t.Column(fmt::format("beta_{}", l + 1));
    if (c >= 0)
      for (int k = 0; k < steps; ++k) p.beta(l, k) = number(k, c);
  }
  for (int j = 0; j < ni; ++j) {
    const int c = t.Column(fmt::format("xi_{}", j + 1));
    if (c >= 0)
      for (int k = 0; k < steps; ++k) p.xi(j, k) = number(k, c);
  }
  p.Validate(network, path);
  return p;
}

}  // namespace

InputProfile ReadInputProfileCsv(const std::string& path, const Network& network, int steps,
                                 const Eigen::VectorXd& beta, const Eigen::VectorXd& xi) {
  return InputProfileFromTable(io::ReadCsvTable(path, "a readable input-profile CSV file"), path, network, steps,
                               beta, xi);
}

InputProfile ParseInputProfileCsv(const std::string& text, const std::string& source, const Network& network,
                                  int steps, const Eigen::VectorXd& beta, const Eigen::VectorXd& xi) {
  return InputProfileFromTable(io::ParseCsvTable(text, source), source, network, steps, beta, xi);
}

}  // namespace rampart::model
