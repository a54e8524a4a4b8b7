// Scenario files (docs/file-formats.md, "Scenario file").
#include "rampart/model/scenario.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "rampart/io/file.h"
#include "rampart/io/json.h"
#include "rampart/model/input_error.h"
#include "rampart/model/multirate.h"
#include "rampart/model/random.h"
#include "rampart/model/limits.h"

namespace rampart::model {

// Defined in the generated default_scenario_json.cc (model/CMakeLists.txt).
extern const char* const kDefaultScenarioJson;

namespace {

using json = nlohmann::json;

using io::DescribeJson;
using Obj = io::JsonObject;

// A list of 1-based numbers in 1..count, returned 0-based.
std::vector<int> IndexList(const Obj& o, const std::string& key, int count, const char* what, bool required) {
  if (!o.Has(key)) {
    if (required)
      throw InputError(o.file(), o.Field(key), fmt::format("a required array of {} numbers", what),
                       "nothing (missing)");
    return {};
  }
  const json& v = o.raw().at(key);
  if (!v.is_array())
    throw InputError(o.file(), o.Field(key), fmt::format("an array of {} numbers", what), DescribeJson(v));
  std::vector<int> out;
  for (size_t k = 0; k < v.size(); ++k) {
    const std::string field = io::IndexField(o.Field(key), k);
    const std::int64_t i = io::JsonInteger(v[k], o.file(), field);
    if (i < 1 || i > count)
      throw InputError(o.file(), field,
                       count == 0 ? fmt::format("no {} (there is none)", what)
                                  : fmt::format("a {} number in 1..{}", what, count),
                       std::to_string(i));
    out.push_back(static_cast<int>(i - 1));
  }
  return out;
}

// A number (the same for every element) or an array of `size` numbers.
Eigen::VectorXd Values(const Obj& o, const std::string& key, int size, const char* per, double fallback,
                       bool required) {
  if (!o.Has(key)) {
    if (required && size > 0)
      throw InputError(o.file(), o.Field(key),
                       fmt::format("a required number or array of {} numbers (one per {})", size, per),
                       "nothing (missing)");
    return Eigen::VectorXd::Constant(size, fallback);
  }
  const json& v = o.raw().at(key);
  if (v.is_array()) {
    if (static_cast<int>(v.size()) != size)
      throw InputError(o.file(), o.Field(key), fmt::format("an array of {} numbers (one per {})", size, per),
                       fmt::format("{} entries", v.size()));
    Eigen::VectorXd out(size);
    for (int k = 0; k < size; ++k) out[k] = io::JsonNumber(v[k], o.file(), io::IndexField(o.Field(key), k));
    return out;
  }
  return Eigen::VectorXd::Constant(size, io::JsonNumber(v, o.file(), o.Field(key)));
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
    const Eigen::VectorXd periods = Values(e, "sensor_periods_s", num_sensors, "sensor", 1.0, true);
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

std::int64_t MaxSteps(const Network& network, int num_sensors) {
  const std::int64_t per_step = std::int64_t{network.NumStates()} + network.NumInputs() + network.NumOffRamps() +
                                network.NumOnRamps() + std::max(0, num_sensors);
  return std::min<std::int64_t>(100'000'000, kMaxHorizonValues / std::max<std::int64_t>(1, per_step));
}

void CheckSteps(std::int64_t steps, const Network& network, int num_sensors, const std::string& source,
                const std::string& field) {
  const std::int64_t limit = MaxSteps(network, num_sensors);
  if (steps < 1 || steps > limit)
    throw InputError(source, field,
                     fmt::format("an integer in 1..{} (the horizon limit for {} states: steps x values per step "
                                 "<= {})",
                                 limit, network.NumStates(), kMaxHorizonValues),
                     std::to_string(steps));
}

std::string ToString(InputSource source) {
  return source == InputSource::kGenerator ? "generator" : "csv";
}

double DefaultXi(const Network& network) { return network.fd.congestion_wave_speed / 2.0; }

InputProfile Scenario::BuildInputProfile() const {
  if (input_source == InputSource::kGenerator)
    return GenerateInputProfile(network, generator, split_ratio, xi, steps, seed);
  // The text read when the scenario was parsed: the profile and an embedded copy
  // (SelfContainedJson) are made from the same bytes.
  const std::string name = input_csv.empty() ? source + ": inputs.csv_text" : input_csv.string();
  return ParseInputProfileCsv(input_csv_text, name, network, steps, split_ratio, xi);
}

std::string SelfContainedJson(const Scenario& scenario) {
  if (scenario.input_source != InputSource::kCsv || scenario.input_csv.empty()) return scenario.json_text;
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(scenario.json_text);
  j["inputs"] = {{"csv_text", scenario.input_csv_text}};
  return j.dump(2) + "\n";
}

MeasurementModel Scenario::BuildMeasurementModel() const {
  return MeasurementModel(network, sensors, noise_variance, DeriveSeed(seed, 2));
}

namespace {

// The "network" object of a scenario file into s->network (docs/file-formats.md).
void ParseScenarioNetwork(const Obj& top, const std::string& file, Scenario* s) {
  // network
  const Obj net = top.Child(
      "network", {"num_sections", "cell_length_m", "time_step_s", "free_flow_speed_m_per_s",
                  "congestion_wave_speed_m_per_s", "critical_density_veh_per_m",
                  "jam_density_veh_per_m", "on_ramp_sections", "off_ramp_sections", "lanes",
                  "on_ramp_length_m", "off_ramp_length_m", "upstream_queue", "capacity_veh_per_s"});
  Network& n = s->network;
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
  n.on_ramp_sections = IndexList(net, "on_ramp_sections", n.num_sections, "section", false);
  n.off_ramp_sections = IndexList(net, "off_ramp_sections", n.num_sections, "section", false);
  if (net.Has("lanes")) {
    const Eigen::VectorXd lanes = Values(net, "lanes", n.num_sections, "section", 1.0, true);
    for (int i = 0; i < lanes.size(); ++i) {
      if (lanes[i] != std::floor(lanes[i]) || lanes[i] < 1 || lanes[i] > 100)
        throw InputError(file, fmt::format("network.lanes[{}]", i + 1), "an integer in 1..100",
                         fmt::format("{}", lanes[i]));
      n.lanes.push_back(static_cast<int>(lanes[i]));
    }
  }
  if (per_section_lengths) {
    const Eigen::VectorXd v = Values(net, "cell_length_m", n.num_sections, "section", 0.0, true);
    n.cell_lengths.assign(v.data(), v.data() + v.size());
    n.cell_length = n.cell_lengths.front();
  }
  auto ramp_lengths = [&](const char* key, int count, const char* per) {
    std::vector<double> out;
    if (!net.Has(key)) return out;
    const Eigen::VectorXd v = Values(net, key, count, per, 0.0, true);
    out.assign(v.data(), v.data() + v.size());
    return out;
  };
  n.on_ramp_lengths = ramp_lengths("on_ramp_length_m", n.NumOnRamps(), "on-ramp");
  n.off_ramp_lengths = ramp_lengths("off_ramp_length_m", n.NumOffRamps(), "off-ramp");
  // One capacity per section [veh/s] (a trapezoid where below lanes v_f rho_c); only an
  // array: a capacity is a cell's, not a lane's. Its range is Network::Validate's.
  if (net.Has("capacity_veh_per_s")) {
    if (!net.raw()["capacity_veh_per_s"].is_array())
      throw InputError(
          file, "network.capacity_veh_per_s",
          fmt::format("an array of {} capacities [veh/s] (one per section)", n.num_sections),
          DescribeJson(net.raw()["capacity_veh_per_s"]));
    const Eigen::VectorXd v =
        Values(net, "capacity_veh_per_s", n.num_sections, "section", 0.0, true);
    n.capacities.assign(v.data(), v.data() + v.size());
  }
  if (net.Has("upstream_queue")) {
    const json& q = net.raw()["upstream_queue"];
    if (!q.is_boolean())
      throw InputError(file, "network.upstream_queue", "true or false", DescribeJson(q));
    n.upstream_queue = q.get<bool>();
  }
  ValidateNetwork(n, file);
  if (n.ContinuityMismatch() > 1e-6) s->warnings.push_back(FormatWarningContinuity(n));
}

// The "sensors" object of a scenario file: layout and noise.
void ParseScenarioSensors(const Obj& top, const std::string& file, Scenario* s) {
  const Network& n = s->network;
  const int ni = n.NumOnRamps(), no = n.NumOffRamps();
  // sensors
  const Obj sens =
      top.Child("sensors", {"sections", "on_ramps", "off_ramps", "noise_variance", "noise_std_veh_per_m"});
  s->sensors.sections = IndexList(sens, "sections", n.num_sections, "section", false);
  s->sensors.on_ramps = IndexList(sens, "on_ramps", ni, "on-ramp", false);
  s->sensors.off_ramps = IndexList(sens, "off_ramps", no, "off-ramp", false);
  s->sensors.Validate(n, file);
  if (sens.Has("noise_variance") == sens.Has("noise_std_veh_per_m"))
    throw InputError(file, "sensors.noise_variance",
                     "exactly one of 'noise_variance' [(veh/m)^2] or 'noise_std_veh_per_m'",
                     sens.Has("noise_variance") ? "both" : "neither");
  if (sens.Has("noise_std_veh_per_m")) {
    const double sd = sens.Number("noise_std_veh_per_m");
    if (sd < 0.0)
      throw InputError(file, "sensors.noise_std_veh_per_m", "a standard deviation >= 0 [veh/m]",
                       fmt::format("{}", sd));
    s->noise_variance = sd * sd;
  } else {
    s->noise_variance = sens.Number("noise_variance");
  }
  if (s->noise_variance < 0.0)
    throw InputError(file, "sensors.noise_variance", "a variance >= 0 [(veh/m)^2]",
                     fmt::format("{}", s->noise_variance));
}

// The optional "initial_state" object (zero when absent), each density in [0, rho_m].
void ParseScenarioInitialState(const Obj& top, const std::string& file, Scenario* s) {
  const Network& n = s->network;
  const int ni = n.NumOnRamps(), no = n.NumOffRamps();
  // initial state
  s->initial_state = Eigen::VectorXd::Zero(n.NumStates());
  if (top.Has("initial_state")) {
    const Obj init = top.Child("initial_state",
                               {"sections_veh_per_m", "on_ramps_veh_per_m", "off_ramps_veh_per_m"});
    s->initial_state.head(n.num_sections) =
        Values(init, "sections_veh_per_m", n.num_sections, "section", 0.0, false);
    s->initial_state.segment(n.num_sections, ni) =
        Values(init, "on_ramps_veh_per_m", ni, "on-ramp", 0.0, false);
    s->initial_state.tail(no) = Values(init, "off_ramps_veh_per_m", no, "off-ramp", 0.0, false);
    for (int j = 0; j < n.NumStates(); ++j) {
      const double v = s->initial_state[j];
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

}

// The "inputs" object: a CSV file (relative to base_dir) or the generator's parameters.
void ParseScenarioInputs(const Obj& top, const std::string& file, const std::filesystem::path& base_dir,
                         Scenario* s) {
  // inputs
  const Obj inputs = top.Child("inputs", {"generator", "csv", "csv_text"});
  const int given = inputs.Has("generator") + inputs.Has("csv") + inputs.Has("csv_text");
  if (given != 1)
    throw InputError(file, "inputs", "exactly one of 'generator', 'csv' or 'csv_text'",
                     given == 0 ? "none" : "more than one");
  if (inputs.Has("csv_text")) {
    s->input_source = InputSource::kCsv;
    const json& v = inputs.raw()["csv_text"];
    if (!v.is_string()) throw InputError(file, "inputs.csv_text", "the CSV text (a string)", DescribeJson(v));
    s->input_csv_text = v.get<std::string>();
  } else if (inputs.Has("csv")) {
    s->input_source = InputSource::kCsv;
    const json& v = inputs.raw()["csv"];
    if (!v.is_string()) throw InputError(file, "inputs.csv", "a file path (string)", DescribeJson(v));
    std::filesystem::path p = v.get<std::string>();
    if (p.is_relative() && !base_dir.empty()) p = base_dir / p;
    s->input_csv = p;
    if (!std::filesystem::is_regular_file(p))
      throw InputError(file, "inputs.csv", "an existing CSV file", "'" + p.string() + "'");
    s->input_csv_text = io::ReadFile(p, io::kDefaultMaxFileBytes, "a readable input-profile CSV file");
  } else {
    s->input_source = InputSource::kGenerator;
    const Obj gen = inputs.Child(
        "generator", {"mainline_demand_veh_per_s", "on_ramp_demand_veh_per_s",
                      "off_ramp_exit_capacity_veh_per_s", "downstream_capacity_veh_per_s",
                      "relative_variation", "correlation_time_s", "bottlenecks", "demand_peaks"});
    ProfileGeneratorSpec& g = s->generator;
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
        throw InputError(file, gen.Field(key), "an array of episodes", DescribeJson(arr));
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
}

}  // namespace

Scenario ParseScenario(const std::string& json_text, const std::string& source_name,
                       const std::filesystem::path& base_dir) {
  const json root = io::ParseJson(json_text, source_name);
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

  ParseScenarioNetwork(top, file, &s);
  const Network& n = s.network;
  const int ni = n.NumOnRamps(), no = n.NumOffRamps();

  // beta and xi
  s.split_ratio = Values(top, "split_ratio", no, "off-ramp", 0.0, true);
  for (int l = 0; l < no; ++l)
    if (!(s.split_ratio[l] >= 0.0 && s.split_ratio[l] <= 1.0))
      throw InputError(file,
                       no > 1 && top.raw()["split_ratio"].is_array()
                           ? fmt::format("split_ratio[{}]", l + 1)
                           : std::string("split_ratio"),
                       "a split ratio in [0, 1]", fmt::format("{}", s.split_ratio[l]));
  s.xi = Values(top, "on_ramp_xi_m_per_s", ni, "on-ramp", DefaultXi(n), false);
  for (int j = 0; j < ni; ++j)
    if (!(s.xi[j] >= 0.0 && s.xi[j] <= n.fd.congestion_wave_speed))
      throw InputError(file, "on_ramp_xi_m_per_s",
                       fmt::format("xi in [0, w_c] = [0, {}] m/s", n.fd.congestion_wave_speed),
                       fmt::format("{}", s.xi[j]));

  ParseScenarioSensors(top, file, &s);

  // steps, seed
  const std::int64_t steps = top.Integer("steps");
  CheckSteps(steps, n, s.sensors.NumSensors(), file, "steps");
  s.steps = static_cast<int>(steps);
  if (top.Has("seed")) {
    const std::int64_t seed = top.Integer("seed");
    if (seed < 0) throw InputError(file, "seed", "an integer >= 0", std::to_string(seed));
    s.seed = static_cast<std::uint64_t>(seed);
  }

  ParseScenarioInitialState(top, file, &s);
  ParseScenarioInputs(top, file, base_dir, &s);
  if (top.Has("estimation")) ParseEstimation(top, &s);
  return s;
}

Scenario LoadScenario(const std::string& path) {
  const std::string text = io::ReadFile(path, io::kDefaultMaxFileBytes, "a readable scenario file (JSON)");
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  return ParseScenario(text, path, base);
}

std::string DefaultScenarioJson() { return kDefaultScenarioJson; }

Scenario DefaultScenario() {
  return ParseScenario(kDefaultScenarioJson, "<embedded default scenario>", {});
}

}  // namespace rampart::model
