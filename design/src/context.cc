// Scenario, sensor lists and regions for the design (include/rampart/design/context.h).
#include "rampart/design/context.h"

#include <algorithm>
#include <charconv>
#include <limits>
#include <cctype>

#include <fmt/format.h>

#include "rampart/design/design.h"
#include "rampart/model/input_error.h"
#include "rampart/model/random.h"

namespace rampart::design {

model::SensorLayout ParseSensorList(const std::string& list, const model::Network& network) {
  model::SensorLayout layout;
  std::string clean;
  for (char c : list)
    if (!std::isspace(static_cast<unsigned char>(c))) clean += c;
  size_t start = 0;
  int index = 0;
  while (start <= clean.size() && !clean.empty()) {
    size_t end = clean.find(',', start);
    if (end == std::string::npos) end = clean.size();
    const std::string token = clean.substr(start, end - start);
    ++index;
    std::string prefix;
    size_t k = 0;
    while (k < token.size() && std::isalpha(static_cast<unsigned char>(token[k]))) prefix += token[k++];
    const std::string digits = token.substr(k);
    long long number = 0;
    const bool numeric = !digits.empty() && std::all_of(digits.begin(), digits.end(), [](char c) {
      return std::isdigit(static_cast<unsigned char>(c));
    });
    // A number too large for 64 bits is out of every range below (never an exception).
    if (numeric && std::from_chars(digits.data(), digits.data() + digits.size(), number).ec != std::errc())
      number = std::numeric_limits<long long>::max();
    auto bad = [&](const std::string& expected) {
      throw InputError("--sensors", fmt::format("token {} '{}'", index, token), expected);
    };
    if (!numeric || number < 1) bad("s<section>, on<on-ramp> or off<off-ramp> with a 1-based number");
    if (prefix == "s") {
      if (number > network.num_sections) bad(fmt::format("a section in 1..{}", network.num_sections));
      layout.sections.push_back(static_cast<int>(number - 1));
    } else if (prefix == "on") {
      if (number > network.NumOnRamps()) bad(fmt::format("an on-ramp in 1..{}", network.NumOnRamps()));
      layout.on_ramps.push_back(static_cast<int>(number - 1));
    } else if (prefix == "off") {
      if (number > network.NumOffRamps()) bad(fmt::format("an off-ramp in 1..{}", network.NumOffRamps()));
      layout.off_ramps.push_back(static_cast<int>(number - 1));
    } else {
      bad("a prefix s, on or off");
    }
    start = end + 1;
    if (end == clean.size()) break;
  }
  if (layout.NumSensors() == 0) throw InputError("--sensors", "", "at least one sensor", "an empty list");
  for (auto* v : {&layout.sections, &layout.on_ramps, &layout.off_ramps}) std::sort(v->begin(), v->end());
  layout.Validate(network, "--sensors");
  return layout;
}

std::string FormatSensorList(const model::SensorLayout& layout) {
  std::vector<std::string> t;
  for (int i : layout.sections) t.push_back(fmt::format("s{}", i + 1));
  for (int j : layout.on_ramps) t.push_back(fmt::format("on{}", j + 1));
  for (int l : layout.off_ramps) t.push_back(fmt::format("off{}", l + 1));
  std::string s;
  for (size_t k = 0; k < t.size(); ++k) s += (k ? "," : "") + t[k];
  return s;
}

std::string StateToken(const model::Network& network, int j) {
  if (j < network.num_sections) return fmt::format("s{}", j + 1);
  if (j < network.num_sections + network.NumOnRamps()) return fmt::format("on{}", j - network.num_sections + 1);
  return fmt::format("off{}", j - network.num_sections - network.NumOnRamps() + 1);
}

void AddSensorForState(const model::Network& network, int j, model::SensorLayout* layout) {
  std::vector<int>* v;
  int index;
  if (j < network.num_sections) {
    v = &layout->sections;
    index = j;
  } else if (j < network.num_sections + network.NumOnRamps()) {
    v = &layout->on_ramps;
    index = j - network.num_sections;
  } else {
    v = &layout->off_ramps;
    index = j - network.num_sections - network.NumOnRamps();
  }
  if (std::find(v->begin(), v->end(), index) == v->end()) {
    v->push_back(index);
    std::sort(v->begin(), v->end());
  }
}

DesignContext MakeDesignContext(model::Scenario scenario) {
  DesignContext c;
  c.profile = scenario.BuildInputProfile();
  c.inputs = c.profile.At(0);
  c.inputs.beta = scenario.split_ratio;
  c.inputs.xi = scenario.xi;
  const double beta_spread = c.profile.beta.size() ? (c.profile.beta.rowwise().maxCoeff() - c.profile.beta.rowwise().minCoeff()).maxCoeff() : 0.0;
  const double xi_spread = c.profile.xi.size() ? (c.profile.xi.rowwise().maxCoeff() - c.profile.xi.rowwise().minCoeff()).maxCoeff() : 0.0;
  if (beta_spread > 0.0 || xi_spread > 0.0) {
    c.inputs.beta = c.profile.beta.col(0);
    c.inputs.xi = c.profile.xi.col(0);
    // The envelope: each distinct (beta, xi) of the profile (piecewise-constant profiles,
    // such as split ratios counted over periods, have few).
    for (int k = 1; k < c.profile.NumSteps(); ++k) {
      const bool same_as_before = c.profile.beta.col(k) == c.profile.beta.col(k - 1) &&
                                  c.profile.xi.col(k) == c.profile.xi.col(k - 1);
      if (same_as_before) continue;
      bool seen = c.profile.beta.col(k) == c.inputs.beta && c.profile.xi.col(k) == c.inputs.xi;
      for (const model::StepInputs& e : c.envelope)
        seen = seen || (e.beta == c.profile.beta.col(k) && e.xi == c.profile.xi.col(k));
      if (seen) continue;
      model::StepInputs e = c.inputs;
      e.beta = c.profile.beta.col(k);
      e.xi = c.profile.xi.col(k);
      c.envelope.push_back(std::move(e));
    }
    c.warnings.push_back(fmt::format(
        "the split ratios or xi vary over the profile (spread {:.3g}, {:.3g}): the certified Lipschitz bound "
        "covers all {} distinct values (the envelope) and the region every step's; the multiplier "
        "formulation's structure uses those of step 1",
        beta_spread, xi_spread, c.envelope.size() + 1));
  }
  c.scenario = std::move(scenario);
  return c;
}

model::Region EnvelopeRegion(const model::ActmModel& model, const DesignContext& context, int runs,
                             double disturbance, double radius, int probes) {
  if (runs < 1) throw InputError("envelope region", "runs", "at least 1", std::to_string(runs));
  const model::Network& net = model.network();
  const int n = model.num_states();
  const Eigen::VectorXd jam = net.JamDensities();
  model::Region r = model.FullRegion();
  r.name = fmt::format("envelope of {} run(s)", runs);
  const model::MinGraph g = model.BuildMinGraph(context.inputs);
  std::vector<std::vector<bool>> visited(g.NumNodes());
  for (int v = 0; v < g.NumNodes(); ++v) visited[v].assign(g.nodes[v].branches.size(), false);
  const int steps = std::max(1, context.scenario.steps);
  model::Random rng(0x656e76656c6f7065ull);  // "envelope"
  Eigen::VectorXd x(n), next(n), probe(n), w(n);
  model::StepInputs step = context.inputs;
  auto mark = [&](const Eigen::VectorXd& state) {
    const model::Regime regime = model.ActiveRegime(state, step);
    for (int v = 0; v < g.NumNodes(); ++v) visited[v][regime.active[v]] = true;
  };
  for (int run = 0; run < runs; ++run) {
    const model::InputProfile profile =
        run == 0 || context.scenario.input_source != model::InputSource::kGenerator
            ? context.profile
            : model::GenerateInputProfile(net, context.scenario.generator, context.inputs.beta, context.inputs.xi, steps,
                                          static_cast<std::uint64_t>(run) * 0x9E3779B97F4A7C15ull + 17);
    x = context.scenario.initial_state.size() == n ? context.scenario.initial_state : Eigen::VectorXd::Zero(n);
    for (int k = 0; k < profile.NumSteps(); ++k) {
      profile.Get(k, &step);
      mark(x);
      for (int t = 0; t < probes; ++t) {
        for (int i = 0; i < n; ++i) probe[i] = std::clamp(x[i] + radius * (2.0 * rng.Uniform() - 1.0), 0.0, jam[i]);
        mark(probe);
      }
      model.Step(x, step, next);
      for (int i = 0; i < n; ++i) w[i] = rng.Normal();
      if (w.norm() > 0.0) w *= disturbance * rng.Uniform() / w.norm();
      for (int i = 0; i < n; ++i) x[i] = std::clamp(next[i] + w[i], 0.0, jam[i]);
    }
  }
  r.allowed = visited;
  return r;
}

model::Region MakeRegionForProfile(const std::string& spec, const model::ActmModel& model,
                                   const DesignContext& context) {
  if (spec == "envelope" || spec.rfind("envelope:", 0) == 0) {
    int runs = 20;
    if (spec.size() > 9) {
      try {
        size_t used = 0;
        runs = std::stoi(spec.substr(9), &used);
        if (used != spec.size() - 9) throw std::invalid_argument(spec);
      } catch (const std::exception&) {
        throw InputError("--region/--class", "", "envelope or envelope:RUNS (RUNS an integer >= 1)", spec);
      }
    }
    // The paper's |w|_Linf as the process disturbance; estimates within 0.01 veh/m.
    return EnvelopeRegion(model, context, runs, 2.875e-3, 0.01, 2);
  }
  model::Region r = MakeRegion(spec, model, context.inputs);
  // Union of the possibly-active branches over every step (inputs move constants only).
  model::Region base = spec == "full" ? model.FullRegion()
                       : spec == "uncongested" ? model.UncongestedRegion(context.inputs)
                                               : ReadRegionFile(spec, model, context.inputs);
  AddBranchesActiveOverProfile(base, model, context, &r.allowed);
  return r;
}

void AddBranchesActiveOverProfile(const model::Region& region, const model::ActmModel& model,
                                  const DesignContext& context, std::vector<std::vector<bool>>* table) {
  std::vector<std::vector<bool>>& uni = *table;
  model::StepInputs step = context.inputs;
  model::MinGraph graph;  // built at the first step, then refreshed (UpdateMinGraph)
  for (int k = 0; k < context.profile.NumSteps(); ++k) {
    step.u = context.profile.u.col(k);
    step.beta = context.profile.beta.col(k);
    step.xi = context.profile.xi.col(k);
    if (k == 0) {
      graph = model.BuildMinGraph(step);
    } else {
      model.UpdateMinGraph(step, &graph);
    }
    const model::JacobianEnclosure enc = model.EncloseJacobian(region, graph, /*jacobian_bounds=*/false);
    if (enc.region_empty) continue;
    for (size_t j = 0; j < uni.size(); ++j)
      for (size_t b = 0; b < uni[j].size(); ++b) uni[j][b] = uni[j][b] || enc.possibly_active[j][b];
  }
}

}  // namespace rampart::design
