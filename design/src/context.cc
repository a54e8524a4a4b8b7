// Scenario, sensor lists and regions for the design (include/rampart/design/context.h).
#include "rampart/design/context.h"

#include <algorithm>
#include <charconv>
#include <limits>
#include <cctype>

#include <fmt/format.h>

#include "rampart/design/design.h"
#include "rampart/model/input_error.h"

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
    c.warnings.push_back(fmt::format(
        "the split ratios or xi vary over the profile (spread {:.3g}, {:.3g}); the design uses those of "
        "step 1",
        beta_spread, xi_spread));
  }
  c.scenario = std::move(scenario);
  return c;
}

model::Region MakeRegionForProfile(const std::string& spec, const model::ActmModel& model,
                                   const DesignContext& context) {
  model::Region r = MakeRegion(spec, model, context.inputs);
  // Union of the possibly-active branches over every step (inputs move constants only).
  model::Region base = spec == "full" ? model.FullRegion()
                       : spec == "uncongested" ? model.UncongestedRegion(context.inputs)
                                               : ReadRegionFile(spec, model, context.inputs);
  std::vector<std::vector<bool>> uni = r.allowed;
  model::StepInputs step = context.inputs;
  for (int k = 0; k < context.profile.NumSteps(); ++k) {
    step.u = context.profile.u.col(k);
    const model::JacobianEnclosure enc = model.EncloseJacobian(base, step);
    if (enc.region_empty) continue;
    for (size_t j = 0; j < uni.size(); ++j)
      for (size_t b = 0; b < uni[j].size(); ++b) uni[j][b] = uni[j][b] || enc.possibly_active[j][b];
  }
  r.allowed = uni;
  return r;
}

}  // namespace rampart::design
