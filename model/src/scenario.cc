// Scenario files (docs/file-formats.md, "Scenario file").
#include "rampart/model/scenario.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "rampart/model/input_error.h"
#include "rampart/model/multirate.h"
#include "rampart/model/random.h"

namespace rampart::model {

// Defined in the generated default_scenario_json.cc (model/CMakeLists.txt).
extern const char* const kDefaultScenarioJson;

namespace {

using json = nlohmann::json;

std::string Describe(const json& j) {
  if (j.is_string()) return fmt::format("the string \"{}\"", j.get<std::string>());
  if (j.is_null()) return "null";
  if (j.is_boolean()) return j.get<bool>() ? "true" : "false";
  if (j.is_number()) return j.dump();
  if (j.is_array()) return fmt::format("an array of {} entries", j.size());
  return "an object";
}

// A JSON object read with field paths for messages and a list of known keys.
class Obj {
 public:
  Obj(const json& j, std::string path, const std::string& file,
      const std::vector<std::string>& known)
      : j_(j), path_(std::move(path)), file_(file) {
    if (!j_.is_object()) throw InputError(file_, path_, "an object {...}", Describe(j_));
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (std::find(known.begin(), known.end(), it.key()) == known.end()) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        throw InputError(file_, Field(it.key()), "one of the known fields (" + list + ")",
                         "an unknown field");
      }
    }
  }

  std::string Field(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  bool Has(const std::string& key) const { return j_.contains(key); }
  const json& Get(const std::string& key, const char* what) const {
    if (!j_.contains(key))
      throw InputError(file_, Field(key), fmt::format("a required {}", what), "nothing (missing)");
    return j_.at(key);
  }
  double NumberOf(const json& v, const std::string& field) const {
    if (v.is_string()) {
      const std::string s = v.get<std::string>();
      if (s == "NaN" || s == "nan" || s == "Infinity" || s == "inf" || s == "-Infinity")
        throw InputError(file_, field, "a finite number", "\"" + s + "\"");
    }
    if (!v.is_number()) throw InputError(file_, field, "a number", Describe(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) throw InputError(file_, field, "a finite number", v.dump());
    return d;
  }
  double Number(const std::string& key) const { return NumberOf(Get(key, "number"), Field(key)); }
  double NumberOr(const std::string& key, double fallback) const {
    return Has(key) ? Number(key) : fallback;
  }
  double Positive(const std::string& key) const {
    const double v = Number(key);
    if (v <= 0.0) throw InputError(file_, Field(key), "a positive number", fmt::format("{}", v));
    return v;
  }
  double NonNegativeOr(const std::string& key, double fallback) const {
    if (!Has(key)) return fallback;
    const double v = Number(key);
    if (v < 0.0) throw InputError(file_, Field(key), "a number >= 0", fmt::format("{}", v));
    return v;
  }
  std::int64_t IntegerOf(const json& v, const std::string& field) const {
    if (!v.is_number_integer() &&
        !(v.is_number_float() && std::floor(v.get<double>()) == v.get<double>()))
      throw InputError(file_, field, "an integer", Describe(v));
    return v.get<std::int64_t>();
  }
  std::int64_t Integer(const std::string& key) const {
    return IntegerOf(Get(key, "integer"), Field(key));
  }
  std::string StringOr(const std::string& key, const std::string& fallback) const {
    if (!Has(key)) return fallback;
    const json& v = j_.at(key);
    if (!v.is_string()) throw InputError(file_, Field(key), "a string", Describe(v));
    return v.get<std::string>();
  }
  // A list of 1-based numbers in 1..count, returned 0-based.
  std::vector<int> IndexList(const std::string& key, int count, const char* what,
                             bool required) const {
    if (!Has(key)) {
      if (required)
        throw InputError(file_, Field(key), fmt::format("a required array of {} numbers", what),
                         "nothing (missing)");
      return {};
    }
    const json& v = j_.at(key);
    if (!v.is_array())
      throw InputError(file_, Field(key), fmt::format("an array of {} numbers", what), Describe(v));
    std::vector<int> out;
    for (size_t k = 0; k < v.size(); ++k) {
      const std::string field = fmt::format("{}[{}]", Field(key), k + 1);
      const std::int64_t i = IntegerOf(v[k], field);
      if (i < 1 || i > count)
        throw InputError(file_, field,
                         count == 0 ? fmt::format("no {} (there is none)", what)
                                    : fmt::format("a {} number in 1..{}", what, count),
                         std::to_string(i));
      out.push_back(static_cast<int>(i - 1));
    }
    return out;
  }
  // A number (the same for every element) or an array of `size` numbers.
  Eigen::VectorXd Values(const std::string& key, int size, const char* per, double fallback,
                         bool required) const {
    if (!Has(key)) {
      if (required && size > 0)
        throw InputError(
            file_, Field(key),
            fmt::format("a required number or array of {} numbers (one per {})", size, per),
            "nothing (missing)");
      return Eigen::VectorXd::Constant(size, fallback);
    }
    const json& v = j_.at(key);
    if (v.is_array()) {
      if (static_cast<int>(v.size()) != size)
        throw InputError(file_, Field(key),
                         fmt::format("an array of {} numbers (one per {})", size, per),
                         fmt::format("{} entries", v.size()));
      Eigen::VectorXd out(size);
      for (int k = 0; k < size; ++k)
        out[k] = NumberOf(v[k], fmt::format("{}[{}]", Field(key), k + 1));
      return out;
    }
    return Eigen::VectorXd::Constant(size, NumberOf(v, Field(key)));
  }
  Obj Child(const std::string& key, const std::vector<std::string>& known) const {
    return Obj(Get(key, "object"), Field(key), file_, known);
  }
  const json& raw() const { return j_; }
  const std::string& file() const { return file_; }

 private:
  const json& j_;
  std::string path_;
  const std::string& file_;
};

// Turns a parse error into a message with line, column and, where it can be found,
// the field whose value failed (a bare NaN or Infinity, which JSON does not allow).
[[noreturn]] void ThrowParseError(const std::string& text, const std::string& file,
                                  const json::parse_error& e) {
  const size_t byte = std::min<size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
  int line = 1, column = 1;
  for (size_t k = 0; k < byte; ++k) {
    if (text[k] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  // The nearest "key": before the error position.
  std::string field;
  const size_t colon = text.rfind(':', byte);
  if (colon != std::string::npos) {
    const size_t close = text.rfind('"', colon);
    if (close != std::string::npos && close > 0) {
      const size_t open = text.rfind('"', close - 1);
      if (open != std::string::npos) field = text.substr(open + 1, close - open - 1);
    }
  }
  size_t token_end = byte;
  size_t token_begin = byte;
  while (token_begin > 0 && std::isalpha(static_cast<unsigned char>(text[token_begin - 1])))
    --token_begin;
  while (token_end < text.size() && std::isalpha(static_cast<unsigned char>(text[token_end])))
    ++token_end;
  const std::string token = text.substr(token_begin, token_end - token_begin);
  if (token == "NaN" || token == "nan" || token == "Infinity" || token == "inf")
    throw InputError(file, field, "a finite number (JSON has no NaN or Infinity)",
                     fmt::format("{} at line {}, column {}", token, line, column));
  throw InputError(file, field.empty() ? "" : field,
                   fmt::format("valid JSON, got a syntax error at line {}, column {}: {}", line,
                               column, e.what()));
}

// Network::Validate names fields without the "network." prefix; add it.
void ValidateNetwork(const Network& net, const std::string& file) {
  try {
    net.Validate(file);
  } catch (const InputError& e) {
    throw InputError(file, "network." + e.field(), e.detail());
  }
}

std::string FormatWarningContinuity(const Network& net) {
  const double cap = net.fd.Capacity();
  const double back = net.fd.congestion_wave_speed * (net.fd.jam_density - net.fd.critical_density);
  return fmt::format(
      "fundamental diagram: v_f rho_c = {:.4f} veh/s but w_c (rho_m - rho_c) = {:.4f} veh/s, so "
      "the continuity assumption of paper section II is broken by {:.2f} %; accepted: demand "
      "and supply stay continuous (the diagram becomes a slightly flat-topped triangle, "
      "docs/model.md)",
      cap, back, 100.0 * net.ContinuityMismatch());
}

// The "estimation" section (protocol.h; docs/file-formats.md).
void ParseEstimation(const Obj& top, Scenario* s) {
  const std::string& file = top.file();
  const Obj e = top.Child(
      "estimation", {"inputs", "demand_noise_relative", "demand_bias_relative", "split_ratios",
                     "split_ratio_variation_relative", "capacity_fluctuation_relative",
                     "process_disturbance_veh_per_m", "measurement_noise_std_veh_per_m",
                     "sensor_periods_s", "training_seed"});
  EstimationProtocol& p = s->estimation;
  p.present = true;
  const std::string inputs = e.StringOr("inputs", "measured");
  if (inputs == "true") p.inputs = InputKnowledge::kTrue;
  else if (inputs == "measured") p.inputs = InputKnowledge::kMeasured;
  else if (inputs == "nominal") p.inputs = InputKnowledge::kNominal;
  else throw InputError(file, "estimation.inputs", "\"true\", \"measured\" or \"nominal\"", "\"" + inputs + "\"");
  p.demand_noise_relative = e.NonNegativeOr("demand_noise_relative", 0.0);
  p.demand_bias_relative = e.NonNegativeOr("demand_bias_relative", 0.0);
  if (p.inputs != InputKnowledge::kMeasured && (e.Has("demand_noise_relative") || e.Has("demand_bias_relative")))
    throw InputError(file, e.Has("demand_noise_relative") ? "estimation.demand_noise_relative" : "estimation.demand_bias_relative",
                     "no demand noise or bias unless inputs is \"measured\"", "inputs \"" + inputs + "\"");
  if (p.demand_bias_relative >= 1.0)
    throw InputError(file, "estimation.demand_bias_relative", "a relative bias < 1", fmt::format("{}", p.demand_bias_relative));
  const std::string split = e.StringOr("split_ratios", "known");
  if (split == "known") p.split_ratios = SplitKnowledge::kKnown;
  else if (split == "nominal") p.split_ratios = SplitKnowledge::kNominal;
  else throw InputError(file, "estimation.split_ratios", "\"known\" or \"nominal\"", "\"" + split + "\"");
  p.split_ratio_variation_relative = e.NonNegativeOr("split_ratio_variation_relative", 0.0);
  p.capacity_fluctuation_relative = e.NonNegativeOr("capacity_fluctuation_relative", 0.0);
  if (p.capacity_fluctuation_relative >= 1.0 / 3.0)
    throw InputError(file, "estimation.capacity_fluctuation_relative", "a value < 1/3 (the AR(1) factor is clipped to +-3)",
                     fmt::format("{}", p.capacity_fluctuation_relative));
  p.process_disturbance_veh_per_m = e.NonNegativeOr("process_disturbance_veh_per_m", 0.0);
  if (!e.Has("measurement_noise_std_veh_per_m"))
    throw InputError(file, "estimation.measurement_noise_std_veh_per_m", "a required standard deviation [veh/m]",
                     "nothing (missing)");
  p.measurement_noise_std_veh_per_m = e.NonNegativeOr("measurement_noise_std_veh_per_m", 0.0);
  const int num_sensors = s->sensors.NumSensors();
  if (e.Has("sensor_periods_s")) {
    const Eigen::VectorXd periods = e.Values("sensor_periods_s", num_sensors, "sensor", 1.0, true);
    p.sensor_periods_s.assign(periods.data(), periods.data() + periods.size());
    const std::vector<int> steps =
        PeriodsInSteps(p.sensor_periods_s, s->network.time_step, file, "estimation.sensor_periods_s");
    for (size_t i = 0; i < steps.size(); ++i)
      if (steps[i] > s->steps)
        throw InputError(file, fmt::format("estimation.sensor_periods_s[{}]", i + 1),
                         fmt::format("a period within the horizon of {} steps", s->steps), std::to_string(steps[i]));
  }
  const std::int64_t training = e.Integer("training_seed");
  if (training < 0)
    throw InputError(file, "estimation.training_seed", "an integer >= 0", std::to_string(training));
  p.training_seed = static_cast<std::uint64_t>(training);
  if (p.training_seed == s->seed)
    throw InputError(file, "estimation.training_seed", fmt::format("a seed other than the test seed {}", s->seed),
                     std::to_string(training));
}

}  // namespace

std::string ToString(InputSource source) {
  return source == InputSource::kGenerator ? "generator" : "csv";
}

double DefaultXi(const Network& network) { return network.fd.congestion_wave_speed / 2.0; }

InputProfile Scenario::BuildInputProfile() const {
  if (input_source == InputSource::kGenerator)
    return GenerateInputProfile(network, generator, split_ratio, xi, steps, seed);
  return ReadInputProfileCsv(input_csv.string(), network, steps, split_ratio, xi);
}

MeasurementModel Scenario::BuildMeasurementModel() const {
  return MeasurementModel(network, sensors, noise_variance, DeriveSeed(seed, 2));
}

Scenario ParseScenario(const std::string& json_text, const std::string& source_name,
                       const std::filesystem::path& base_dir) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::parse_error& e) {
    ThrowParseError(json_text, source_name, e);
  }
  const std::string& file = source_name;
  const Obj top(root, "", file,
                {"format_version", "name", "description", "network", "split_ratio",
                 "on_ramp_xi_m_per_s", "sensors", "initial_state", "steps", "seed", "inputs",
                 "estimation"});
  Scenario s;
  s.source = source_name;
  s.json_text = json_text;
  if (top.Has("format_version")) {
    const std::int64_t v = top.Integer("format_version");
    if (v != 1) throw InputError(file, "format_version", "1", std::to_string(v));
  }
  s.name = top.StringOr("name", "scenario");
  s.description = top.StringOr("description", "");

  // network
  const Obj net = top.Child(
      "network", {"num_sections", "cell_length_m", "time_step_s", "free_flow_speed_m_per_s",
                  "congestion_wave_speed_m_per_s", "critical_density_veh_per_m",
                  "jam_density_veh_per_m", "on_ramp_sections", "off_ramp_sections", "lanes",
                  "on_ramp_length_m", "off_ramp_length_m", "upstream_queue"});
  Network& n = s.network;
  const std::int64_t sections = net.Integer("num_sections");
  if (sections < 1 || sections > 1000000)
    throw InputError(file, "network.num_sections", "an integer in 1..1000000",
                     std::to_string(sections));
  n.num_sections = static_cast<int>(sections);
  // A number (every section and ramp) or one length per section (docs/file-formats.md).
  const bool per_section_lengths = net.Has("cell_length_m") && net.raw()["cell_length_m"].is_array();
  if (!per_section_lengths) n.cell_length = net.Number("cell_length_m");
  n.time_step = net.Number("time_step_s");
  n.fd.free_flow_speed = net.Number("free_flow_speed_m_per_s");
  n.fd.congestion_wave_speed = net.Number("congestion_wave_speed_m_per_s");
  n.fd.critical_density = net.Number("critical_density_veh_per_m");
  n.fd.jam_density = net.Number("jam_density_veh_per_m");
  n.on_ramp_sections = net.IndexList("on_ramp_sections", n.num_sections, "section", false);
  n.off_ramp_sections = net.IndexList("off_ramp_sections", n.num_sections, "section", false);
  if (net.Has("lanes")) {
    const Eigen::VectorXd lanes = net.Values("lanes", n.num_sections, "section", 1.0, true);
    for (int i = 0; i < lanes.size(); ++i) {
      if (lanes[i] != std::floor(lanes[i]) || lanes[i] < 1 || lanes[i] > 100)
        throw InputError(file, fmt::format("network.lanes[{}]", i + 1), "an integer in 1..100",
                         fmt::format("{}", lanes[i]));
      n.lanes.push_back(static_cast<int>(lanes[i]));
    }
  }
  if (per_section_lengths) {
    const Eigen::VectorXd v = net.Values("cell_length_m", n.num_sections, "section", 0.0, true);
    n.cell_lengths.assign(v.data(), v.data() + v.size());
    n.cell_length = n.cell_lengths.front();
  }
  auto ramp_lengths = [&](const char* key, int count, const char* per) {
    std::vector<double> out;
    if (!net.Has(key)) return out;
    const Eigen::VectorXd v = net.Values(key, count, per, 0.0, true);
    out.assign(v.data(), v.data() + v.size());
    return out;
  };
  n.on_ramp_lengths = ramp_lengths("on_ramp_length_m", n.NumOnRamps(), "on-ramp");
  n.off_ramp_lengths = ramp_lengths("off_ramp_length_m", n.NumOffRamps(), "off-ramp");
  if (net.Has("upstream_queue")) {
    const json& q = net.raw()["upstream_queue"];
    if (!q.is_boolean())
      throw InputError(file, "network.upstream_queue", "true or false", Describe(q));
    n.upstream_queue = q.get<bool>();
  }
  ValidateNetwork(n, file);
  if (n.ContinuityMismatch() > 1e-6) s.warnings.push_back(FormatWarningContinuity(n));
  const int ni = n.NumOnRamps(), no = n.NumOffRamps();

  // beta and xi
  s.split_ratio = top.Values("split_ratio", no, "off-ramp", 0.0, true);
  for (int l = 0; l < no; ++l)
    if (!(s.split_ratio[l] >= 0.0 && s.split_ratio[l] <= 1.0))
      throw InputError(file,
                       no > 1 && top.raw()["split_ratio"].is_array()
                           ? fmt::format("split_ratio[{}]", l + 1)
                           : std::string("split_ratio"),
                       "a split ratio in [0, 1]", fmt::format("{}", s.split_ratio[l]));
  s.xi = top.Values("on_ramp_xi_m_per_s", ni, "on-ramp", DefaultXi(n), false);
  for (int j = 0; j < ni; ++j)
    if (!(s.xi[j] >= 0.0 && s.xi[j] <= n.fd.congestion_wave_speed))
      throw InputError(file, "on_ramp_xi_m_per_s",
                       fmt::format("xi in [0, w_c] = [0, {}] m/s", n.fd.congestion_wave_speed),
                       fmt::format("{}", s.xi[j]));

  // sensors
  const Obj sens =
      top.Child("sensors", {"sections", "on_ramps", "off_ramps", "noise_variance", "noise_std_veh_per_m"});
  s.sensors.sections = sens.IndexList("sections", n.num_sections, "section", false);
  s.sensors.on_ramps = sens.IndexList("on_ramps", ni, "on-ramp", false);
  s.sensors.off_ramps = sens.IndexList("off_ramps", no, "off-ramp", false);
  s.sensors.Validate(n, file);
  if (sens.Has("noise_variance") == sens.Has("noise_std_veh_per_m"))
    throw InputError(file, "sensors.noise_variance",
                     "exactly one of 'noise_variance' [(veh/m)^2] or 'noise_std_veh_per_m'",
                     sens.Has("noise_variance") ? "both" : "neither");
  if (sens.Has("noise_std_veh_per_m")) {
    const double sd = sens.Number("noise_std_veh_per_m");
    if (sd < 0.0)
      throw InputError(file, "sensors.noise_std_veh_per_m", "a standard deviation >= 0 [veh/m]",
                       fmt::format("{}", sd));
    s.noise_variance = sd * sd;
  } else {
    s.noise_variance = sens.Number("noise_variance");
  }
  if (s.noise_variance < 0.0)
    throw InputError(file, "sensors.noise_variance", "a variance >= 0 [(veh/m)^2]",
                     fmt::format("{}", s.noise_variance));

  // steps, seed
  const std::int64_t steps = top.Integer("steps");
  if (steps < 1 || steps > 100000000)
    throw InputError(file, "steps", "an integer in 1..100000000", std::to_string(steps));
  s.steps = static_cast<int>(steps);
  if (top.Has("seed")) {
    const std::int64_t seed = top.Integer("seed");
    if (seed < 0) throw InputError(file, "seed", "an integer >= 0", std::to_string(seed));
    s.seed = static_cast<std::uint64_t>(seed);
  }

  // initial state
  s.initial_state = Eigen::VectorXd::Zero(n.NumStates());
  if (top.Has("initial_state")) {
    const Obj init = top.Child("initial_state",
                               {"sections_veh_per_m", "on_ramps_veh_per_m", "off_ramps_veh_per_m"});
    s.initial_state.head(n.num_sections) =
        init.Values("sections_veh_per_m", n.num_sections, "section", 0.0, false);
    s.initial_state.segment(n.num_sections, ni) =
        init.Values("on_ramps_veh_per_m", ni, "on-ramp", 0.0, false);
    s.initial_state.tail(no) = init.Values("off_ramps_veh_per_m", no, "off-ramp", 0.0, false);
    for (int j = 0; j < n.NumStates(); ++j) {
      const double v = s.initial_state[j];
      if (!(v >= 0.0 && v <= n.JamDensity(j))) {
        const char* part = j < n.num_sections        ? "sections_veh_per_m"
                           : j < n.num_sections + ni ? "on_ramps_veh_per_m"
                                                     : "off_ramps_veh_per_m";
        throw InputError(file, fmt::format("initial_state.{}", part),
                         fmt::format("densities in [0, rho_m] = [0, {}] veh/m ({})",
                                     n.JamDensity(j), n.StateName(j)),
                         fmt::format("{}", v));
      }
    }
  }

  // inputs
  const Obj inputs = top.Child("inputs", {"generator", "csv"});
  if (inputs.Has("generator") == inputs.Has("csv"))
    throw InputError(file, "inputs", "exactly one of 'generator' or 'csv'",
                     inputs.Has("csv") ? "both" : "neither");
  if (inputs.Has("csv")) {
    s.input_source = InputSource::kCsv;
    const json& v = inputs.raw()["csv"];
    if (!v.is_string()) throw InputError(file, "inputs.csv", "a file path (string)", Describe(v));
    std::filesystem::path p = v.get<std::string>();
    if (p.is_relative() && !base_dir.empty()) p = base_dir / p;
    s.input_csv = p;
    if (!std::filesystem::is_regular_file(p))
      throw InputError(file, "inputs.csv", "an existing CSV file", "'" + p.string() + "'");
  } else {
    s.input_source = InputSource::kGenerator;
    const Obj gen = inputs.Child(
        "generator", {"mainline_demand_veh_per_s", "on_ramp_demand_veh_per_s",
                      "off_ramp_exit_capacity_veh_per_s", "downstream_capacity_veh_per_s",
                      "relative_variation", "correlation_time_s", "bottlenecks", "demand_peaks"});
    ProfileGeneratorSpec& g = s.generator;
    g.mainline_demand_veh_per_s =
        gen.NonNegativeOr("mainline_demand_veh_per_s", g.mainline_demand_veh_per_s);
    g.on_ramp_demand_veh_per_s =
        gen.NonNegativeOr("on_ramp_demand_veh_per_s", g.on_ramp_demand_veh_per_s);
    g.off_ramp_exit_capacity_veh_per_s =
        gen.NonNegativeOr("off_ramp_exit_capacity_veh_per_s", g.off_ramp_exit_capacity_veh_per_s);
    g.downstream_capacity_veh_per_s =
        gen.NonNegativeOr("downstream_capacity_veh_per_s", g.downstream_capacity_veh_per_s);
    g.relative_variation = gen.NonNegativeOr("relative_variation", g.relative_variation);
    if (gen.Has("correlation_time_s"))
      g.correlation_time_seconds = gen.Positive("correlation_time_s");
    auto episodes = [&](const char* key, const char* value_key) {
      std::vector<std::pair<std::pair<double, double>, double>> out;
      if (!gen.Has(key)) return out;
      const json& arr = gen.raw()[key];
      if (!arr.is_array())
        throw InputError(file, gen.Field(key), "an array of episodes", Describe(arr));
      for (size_t k = 0; k < arr.size(); ++k) {
        const Obj e(arr[k], fmt::format("{}[{}]", gen.Field(key), k + 1), file,
                    {"start_s", "end_s", value_key});
        const double start = e.Number("start_s"), end = e.Number("end_s");
        if (start > end)
          throw InputError(file, e.Field("end_s"), fmt::format("end_s >= start_s = {}", start),
                           fmt::format("{}", end));
        const double value = e.Number(value_key);
        if (value < 0.0)
          throw InputError(file, e.Field(value_key), "a number >= 0", fmt::format("{}", value));
        out.push_back({{start, end}, value});
      }
      return out;
    };
    for (const auto& [t, v] : episodes("bottlenecks", "downstream_capacity_veh_per_s"))
      g.bottlenecks.push_back({t.first, t.second, v});
    for (const auto& [t, v] : episodes("demand_peaks", "factor"))
      g.demand_peaks.push_back({t.first, t.second, v});
    std::string error;
    if (!g.IsValid(&error)) throw InputError(file, "inputs.generator", error);
  }
  if (top.Has("estimation")) ParseEstimation(top, &s);
  return s;
}

Scenario LoadScenario(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path))
    throw InputError(path, "", "a readable scenario file (JSON)", "a file that cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  return ParseScenario(text.str(), path, base);
}

std::string DefaultScenarioJson() { return kDefaultScenarioJson; }

Scenario DefaultScenario() {
  return ParseScenario(kDefaultScenarioJson, "<embedded default scenario>", {});
}

}  // namespace rampart::model
