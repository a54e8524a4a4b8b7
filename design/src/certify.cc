// Design / certification requests end to end (include/rampart/design/certify.h).
#include "rampart/design/certify.h"

#include <algorithm>
#include <chrono>

#include <fmt/format.h>

#include "rampart/model/input_error.h"
#include "rampart/model/noise_weights.h"

namespace rampart::design {
namespace {

// The regime classes of a switched request: class 1 is the request's region at its alpha
// (fixed), then each --class (its rate free unless the rates are fixed).
std::vector<SwitchedClassInput> SwitchedClasses(const DesignContext& context, const DesignRequest& request,
                                                const model::ActmModel& model, const model::Region& region,
                                                const MultiplierStructure& structure, double alpha) {
  std::vector<SwitchedClassInput> classes;
  SwitchedClassInput first;
  first.spec = region.name;
  first.region = region;
  first.structure = structure;
  first.alpha = alpha;
  first.allow_growth = false;
  classes.push_back(std::move(first));
  for (size_t c = 0; c < request.classes.size(); ++c) {
    SwitchedClassInput k;
    k.spec = request.classes[c].spec;
    k.region = request.classes[c].region;
    k.structure = BuildMultiplierStructure(model, context.inputs, k.region);
    k.alpha = request.class_alphas.empty() ? 0.0 : request.class_alphas[c];
    k.allow_growth = !request.switched_options.fixed_rates;
    classes.push_back(std::move(k));
  }
  return classes;
}

// Disturbance groups without given scales (docs/lmi-derivations.md, "Disturbance groups"):
// the objective's scales, in the units of w; false when there is nothing to set.
bool SetChannelScales(const DesignRequest& request, const model::Scenario& scenario, const ObserverProblem& d,
                      SwitchedOptions* switched_options_out) {
  SwitchedOptions& switched_options = *switched_options_out;
  if (switched_options.disturbance_groups == "single" || switched_options.channel_scale.size() != 0) return false;
  if (request.disturbance_scale == "protocol") {
    Eigen::VectorXd rms = model::DisturbanceChannelRms(scenario, model::DisturbanceTrainingSeed(scenario),
                                                       &switched_options.channel_scale_source);
    const int n = d.n(), p = d.p();
    if (d.q() == n + p) {
      for (int i = 0; i < n; ++i) rms[i] /= d.Bw(i, i);
      for (int i = 0; i < p; ++i) rms[n + i] /= d.Dw(i, n + i);
    }
    switched_options.channel_scale = rms;
  } else if (request.disturbance_scale != "equal") {
    throw InputError("--disturbance-scale", "", "protocol or equal", request.disturbance_scale);
  }
  return true;
}

// Queue tails and ramp queues first (the patterns of docs/paper-notes.md section 3), then by state.
void RankWitnesses(std::vector<DecouplingWitness>* witnesses) {
  auto rank = [](const DecouplingWitness& w) {
    if (w.kind == "queue tail") return 0;
    if (w.kind.rfind("ramp queue", 0) == 0) return 1;
    return 2;
  };
  std::stable_sort(witnesses->begin(), witnesses->end(), [&](const DecouplingWitness& a, const DecouplingWitness& b) {
    return rank(a) != rank(b) ? rank(a) < rank(b) : a.state < b.state;
  });
}

// What a certified gain file records besides the certificate: region, scenario, sensor
// names, the A and gamma the design used, noise weights, warnings.
void DescribeCertifiedGains(const model::Scenario& scenario, const DesignRequest& request, const DesignOptions& design,
                            DesignOutcome* outcome) {
  DesignOutcome& out = *outcome;
  const model::Network& net = scenario.network;
  GainFile& g = out.gains;
  g.region = out.region;
  g.scenario_json = model::SelfContainedJson(scenario);  // no file outside the gain file
  g.sensor_names.clear();
  for (int k = 0; k < out.layout.NumSensors(); ++k) g.sensor_names.push_back(out.layout.SensorName(net, k));
  g.a_source = out.info.a_source;
  g.noise_weights = request.problem.weights;
  g.gamma_certified = design.formulation == Formulation::kMultiplier || request.switched ? true : out.info.gamma_certified;
  g.gamma_lower_bound = out.info.gamma_lower_bound;
  g.warnings = out.warnings;
}

}  // namespace

DesignOutcome RunDesign(const DesignContext& context, const DesignRequest& request_in) {
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  DesignRequest request = request_in;
  auto say = [&](const std::string& line) {
    if (request.progress) request.progress(line);
  };
  if (request.time_limit_seconds > 0.0)
    request.design.backend.solver.max_time_seconds =
        std::min(request.design.backend.solver.max_time_seconds, request.time_limit_seconds);
  DesignOutcome out;
  const model::Scenario& scenario = context.scenario;
  const model::Network& net = scenario.network;
  out.layout = request.sensors ? *request.sensors : scenario.sensors;
  out.layout.Validate(net, request.sensors ? "--sensors" : scenario.source);
  out.measured_states = out.layout.StateIndices(net);
  const model::ActmModel model(net);
  out.region = request.region;
  if (out.region.lower.size() != net.NumStates() || out.region.upper.size() != net.NumStates())
    throw InputError("region '" + out.region.name + "'", "lower/upper",
                     fmt::format("boxes of {} entries (the scenario's states)", net.NumStates()),
                     fmt::format("{} and {}", out.region.lower.size(), out.region.upper.size()));
  const Eigen::MatrixXd C = out.layout.OutputMatrix(net);
  ProblemOptions problem = request.problem;
  problem.envelope.insert(problem.envelope.end(), context.envelope.begin(), context.envelope.end());
  const ObserverProblem d = MakeObserverProblem(model, context.inputs, C, out.region, problem, &out.info);
  out.warnings = context.warnings;
  if (request.design.formulation != Formulation::kMultiplier)
    out.warnings.insert(out.warnings.end(), out.info.warnings.begin(), out.info.warnings.end());

  DesignOptions design = request.design;
  say(fmt::format("certify: region '{}' ready, {:.1f} s; solving", out.region.name, elapsed()));
  std::vector<SwitchedClassInput> classes;
  const model::Region* witness_class = &out.region;
  if (request.switched) {
    // docs/lmi-derivations.md, "switched": one P, one L, a rate per regime class.
    if (request.search) throw InputError("--search", "", "not available with the switched formulation", "--search");
    if (!request.class_alphas.empty() && request.class_alphas.size() != request.classes.size())
      throw InputError("--class-alpha", "", fmt::format("one rate per --class ({})", request.classes.size()),
                       std::to_string(request.class_alphas.size()));
    classes = SwitchedClasses(context, request, model, out.region, d.structure, design.alpha);
    for (const SwitchedClassInput& k : classes)
      if (!k.allow_growth && k.alpha >= 0.0) witness_class = &k.region;
    SwitchedOptions switched_options = request.switched_options;
    if (!switched_options.progress) switched_options.progress = request.progress;
    if (SetChannelScales(request, scenario, d, &switched_options))
      say(fmt::format("certify: disturbance groups '{}', scales: {}", switched_options.disturbance_groups,
                      switched_options.channel_scale_source));
    if (switched_options.two_stage) {
      // Class 1 alone (the ordinary multiplier design), then each class's rate for its P, L.
      GainFile first_gain;
      DesignOptions first_options = design;
      first_options.formulation = Formulation::kMultiplier;
      // With disturbance groups class 1's gain is the grouped design of class 1 alone (its P and
      // L chosen for the group gains), not the one-ball multiplier design.
      const bool grouped = switched_options.disturbance_groups != "single";
      const DesignSummary first =
          grouped ? SolveSwitched(d, {classes.front()}, design, switched_options, &first_gain, &out.program)
                  : SolveTheoremOne(d, first_options, &first_gain, &out.program);
      say(fmt::format("certify: two stages: class 1 '{}' {} after {:.1f} s", out.region.name, ToString(first.status),
                      elapsed()));
      out.summary = first.is_certified() ? SolveSwitchedForGain(d, classes, first_gain, design, switched_options, &out.gains)
                                         : first;
      if (first.is_certified()) out.summary.seconds += first.seconds;
    } else {
      out.summary = SolveSwitched(d, classes, design, switched_options, &out.gains, &out.program);
    }
  } else if (request.search) {
    out.search = SearchAlphaMu0(d, design, request.search_options);
    if (out.search->found) design.alpha = out.search->best_alpha;
  }
  if (!request.switched) out.summary = SolveTheoremOne(d, design, &out.gains, &out.program);
  say(fmt::format("certify: {} after {:.1f} s", ToString(out.summary.status), elapsed()));

  if (out.summary.is_certified()) {
    DescribeCertifiedGains(scenario, request, design, &out);
    return out;
  }

  // Not certified: what the refutation names (FormatRefutation writes the words).
  out.network = net;
  out.formulation_name = request.switched ? std::string("switched") : ToString(design.formulation);
  out.alpha = design.alpha;
  if (request.find_witnesses) {
    out.witnesses_searched = true;
    if (design.formulation != Formulation::kMultiplier)
      out.undetectable = FindUndetectableMode(d.A, C, design.alpha, net);
    const std::vector<int> unmeasured = out.layout.UnmeasuredStates(net);
    WitnessSearchOptions witness_options = request.witness_options;
    if (!witness_options.progress) witness_options.progress = request.progress;
    if (request.time_limit_seconds > 0.0) {
      const double left = std::max(1e-3, request.time_limit_seconds - elapsed());
      witness_options.time_limit_seconds =
          witness_options.time_limit_seconds > 0.0 ? std::min(witness_options.time_limit_seconds, left) : left;
    }
    out.witness_samples = request.witness_options.samples;
    out.witness_exhaustive = request.witness_options.exhaustive;
    out.witness_time_limit_seconds =
        request.time_limit_seconds > 0.0 ? request.time_limit_seconds : witness_options.time_limit_seconds;
    // Switched with fixed rates: a witness refutes any class asked for alpha_c >= 0; the
    // search runs on the last such class (class 1 otherwise), usually the widest.
    const model::Region& witness_region = request.switched ? *witness_class : out.region;
    out.witness_region = witness_region.name;
    say(fmt::format("certify: witness search over {} unmeasured state(s) in region '{}'", unmeasured.size(),
                    witness_region.name));
    out.witnesses = FindDecouplingWitnesses(model, context.inputs, witness_region, unmeasured, witness_options,
                                            &out.witness_search);
    RankWitnesses(&out.witnesses);
  }
  out.refutation = FormatRefutation(out);
  return out;
}

DesignOutcome RunGreedyDesign(const DesignContext& context, DesignRequest request, int max_rounds,
                              std::vector<int>* added, const std::function<void(int, int)>& on_add) {
  const model::Network& net = context.scenario.network;
  DesignOutcome outcome = RunDesign(context, request);
  for (int round = 1; round <= max_rounds && !outcome.summary.is_certified(); ++round) {
    // Every decoupled state found is necessary, so add them all at once; with no
    // structural witness left, add the first unmeasured state.
    model::SensorLayout layout = outcome.layout;
    std::vector<int> states;
    for (const DecouplingWitness& w : outcome.witnesses) states.push_back(w.state);
    if (states.empty()) {
      const std::vector<int> unmeasured = layout.UnmeasuredStates(net);
      if (unmeasured.empty()) break;
      states.push_back(unmeasured.front());
    }
    for (int state : states) {
      AddSensorForState(net, state, &layout);
      if (added) added->push_back(state);
      if (on_add) on_add(round, state);
    }
    request.sensors = layout;
    outcome = RunDesign(context, request);
  }
  return outcome;
}

}  // namespace rampart::design
