// Input profiles: the seeded generator and CSV reading/writing (profiles.h).
#include "rampart/model/profiles.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "rampart/model/input_error.h"
#include "rampart/model/random.h"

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
      if (!std::isfinite(u(r, k)) || u(r, k) < 0.0)
        throw InputError(source, fmt::format("{} (step {})", names[2 + r], k + 1),
                         "a finite flow >= 0 [veh/s]", fmt::format("{}", u(r, k)));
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
  const double cap_first = network.Lanes(0) * network.fd.Capacity();
  const double cap_last = network.Lanes(network.num_sections - 1) * network.fd.Capacity();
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
  const std::vector<std::string> cols = InputProfileColumns(network);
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

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    // Trim spaces and a trailing carriage return.
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

}  // namespace

InputProfile ReadInputProfileCsv(const std::string& path, const Network& network, int steps,
                                 const Eigen::VectorXd& beta, const Eigen::VectorXd& xi) {
  std::ifstream in(path);
  if (!in)
    throw InputError(path, "", "a readable input-profile CSV file", "a file that cannot be opened");
  std::string line;
  if (!std::getline(in, line))
    throw InputError(path, "", "a header row naming the columns", "an empty file");
  const std::vector<std::string> header = SplitCsvLine(line);
  const std::vector<std::string> known = InputProfileColumns(network);
  std::map<std::string, int> column;
  for (size_t c = 0; c < header.size(); ++c) {
    if (std::find(known.begin(), known.end(), header[c]) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(path, "header", "columns among " + list,
                       fmt::format("unknown column '{}' (column {})", header[c], c + 1));
    }
    if (!column.emplace(header[c], static_cast<int>(c)).second)
      throw InputError(path, "header", "each column once", fmt::format("'{}' repeated", header[c]));
  }
  for (size_t c = 2; c < 4 + network.NumOnRamps() + network.NumOffRamps(); ++c)
    if (!column.count(known[c]))
      throw InputError(path, "header", fmt::format("a column '{}'", known[c]), "no such column");
  InputProfile p;
  const int m = network.NumInputs(), ni = network.NumOnRamps(), no = network.NumOffRamps();
  p.u.resize(m, steps);
  p.beta = beta.replicate(1, steps);
  p.xi = xi.replicate(1, steps);
  int row = 0;
  int line_number = 1;
  while (row < steps && std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = SplitCsvLine(line);
    if (cells.size() != header.size())
      throw InputError(path, fmt::format("line {}", line_number),
                       fmt::format("{} comma-separated values", header.size()),
                       std::to_string(cells.size()));
    auto number = [&](const std::string& name) {
      const std::string& text = cells[column.at(name)];
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
        throw InputError(path, fmt::format("{} (line {})", name, line_number), "a finite number",
                         "'" + text + "'");
      return v;
    };
    for (const auto& name : {"step", "time_s"})
      if (column.count(name)) number(name);
    p.u(0, row) = number("f_in");
    p.u(1, row) = number("f_out");
    for (int j = 0; j < ni; ++j) p.u(2 + j, row) = number(fmt::format("fhat_{}", j + 1));
    for (int l = 0; l < no; ++l) p.u(2 + ni + l, row) = number(fmt::format("fcheck_{}", l + 1));
    for (int l = 0; l < no; ++l)
      if (column.count(fmt::format("beta_{}", l + 1)))
        p.beta(l, row) = number(fmt::format("beta_{}", l + 1));
    for (int j = 0; j < ni; ++j)
      if (column.count(fmt::format("xi_{}", j + 1)))
        p.xi(j, row) = number(fmt::format("xi_{}", j + 1));
    ++row;
  }
  if (row < steps)
    throw InputError(path, "rows", fmt::format("at least {} data rows (one per step)", steps),
                     std::to_string(row));
  p.Validate(network, path);
  return p;
}

}  // namespace rampart::model
