// Design / certification requests end to end (include/rampart/design/certify.h).
#include "rampart/design/certify.h"

#include <algorithm>

#include <fmt/format.h>

namespace rampart::design {

DesignOutcome RunDesign(const DesignContext& context, const DesignRequest& request) {
  DesignOutcome out;
  const model::Scenario& scenario = context.scenario;
  const model::Network& net = scenario.network;
  out.layout = request.sensors.empty() ? scenario.sensors : ParseSensorList(request.sensors, net);
  out.layout.Validate(net, request.sensors.empty() ? scenario.source : "--sensors");
  out.measured_states = out.layout.StateIndices(net);
  const model::ActmModel model(net);
  out.region = MakeRegionForProfile(request.region, model, context);
  const Eigen::MatrixXd C = out.layout.OutputMatrix(net);
  const ObserverProblem d = MakeObserverProblem(model, context.inputs, C, out.region, request.problem, &out.info);
  out.warnings = context.warnings;
  if (request.design.formulation != Formulation::kMultiplier)
    out.warnings.insert(out.warnings.end(), out.info.warnings.begin(), out.info.warnings.end());

  DesignOptions design = request.design;
  if (request.search) {
    out.search = SearchAlphaMu0(d, design, request.search_options);
    if (out.search->found) design.alpha = out.search->best_alpha;
  }
  out.summary = SolveTheoremOne(d, design, &out.gains, &out.program);

  if (out.summary.is_certified()) {
    GainFile& g = out.gains;
    g.region = out.region;
    g.scenario_json = scenario.json_text;
    g.sensor_names.clear();
    for (int k = 0; k < out.layout.NumSensors(); ++k) g.sensor_names.push_back(out.layout.SensorName(net, k));
    g.a_source = out.info.a_source;
    g.gamma_certified = design.formulation == Formulation::kMultiplier ? true : out.info.gamma_certified;
    g.gamma_lower_bound = out.info.gamma_lower_bound;
    g.warnings = out.warnings;
    return out;
  }

  // Not certified: say why, in the layout's terms.
  const std::string layout_words = fmt::format("{} sensors ({}) for {} states", out.layout.NumSensors(),
                                               FormatSensorList(out.layout), net.NumStates());
  std::string& r = out.refutation;
  if (out.summary.status == DesignStatus::kInfeasible) {
    r = fmt::format(
        "Refuted: no observer gain has a certificate of Theorem 1 ({} formulation, alpha = {}) for {} on region "
        "'{}'. The SDP solver reports the LMIs infeasible; its infeasibility certificate (a dual ray Y >= 0 with "
        "tr(F_i Y) = 0 and tr(F_0 Y) > 0), checked on its own: {}.\n",
        ToString(design.formulation), design.alpha, layout_words, out.region.name, out.summary.ray.Report());
  } else if (out.summary.status == DesignStatus::kRecheckFailed) {
    r = fmt::format(
        "Not certified: {}. The numbers violate LMI 1 or 2 (see the certificate blocks); rampart writes no gain "
        "file.\n",
        out.summary.message);
  } else {
    r = "No conclusion: " + out.summary.message + "\n";
  }
  if (request.find_witnesses) {
    if (design.formulation != Formulation::kMultiplier) {
      out.undetectable = FindUndetectableMode(d.A, C, design.alpha, net);
      if (out.undetectable.found) r += "\nWhy (A and the layout): " + out.undetectable.explanation + "\n";
    }
    const std::vector<int> unmeasured = out.layout.UnmeasuredStates(net);
    out.witnesses = FindDecouplingWitnesses(model, context.inputs, out.region, unmeasured, request.witness_options,
                                            &out.witness_search);
    // What the search established (docs/lmi-derivations.md, "Witnesses: what the search guarantees").
    int proved_none = 0, no_regime = 0, sampled = 0;
    std::string none_tokens, sampled_tokens;
    for (const StateWitnessSearch& s : out.witness_search) {
      if (s.outcome == WitnessOutcome::kNoDecouplingPattern || s.outcome == WitnessOutcome::kNoRealizablePattern) {
        none_tokens += (none_tokens.empty() ? "" : ",") + StateToken(net, s.state);
        (s.outcome == WitnessOutcome::kNoDecouplingPattern ? proved_none : no_regime)++;
      } else if (s.outcome == WitnessOutcome::kNotExhaustive) {
        sampled_tokens += (sampled_tokens.empty() ? "" : ",") + StateToken(net, s.state);
        ++sampled;
      }
    }
    std::string search_words = fmt::format(
        "every branch pattern of the nodes that read each unmeasured state enumerated, each decoupling one "
        "checked for an interior point of the region by an LP, each witness verified on the model");
    if (sampled > 0)
      search_words += fmt::format("; {} state(s) ({}) had too many patterns and were sampled ({} samples)", sampled,
                                  sampled_tokens, request.witness_options.samples);
    if (!request.witness_options.exhaustive)
      search_words = fmt::format("sampled, {} samples", request.witness_options.samples);
    // Queue tails and ramp queues first (the patterns of docs/paper-notes.md section 3), then by state.
    auto rank = [](const DecouplingWitness& w) {
      if (w.kind == "queue tail") return 0;
      if (w.kind.rfind("ramp queue", 0) == 0) return 1;
      return 2;
    };
    std::stable_sort(out.witnesses.begin(), out.witnesses.end(), [&](const DecouplingWitness& a, const DecouplingWitness& b) {
      return rank(a) != rank(b) ? rank(a) < rank(b) : a.state < b.state;
    });
    if (!out.witnesses.empty()) {
      r += fmt::format(
          "\nWhy (the region's regimes): {} unmeasured state(s) decouple in some regime of region '{}' ({}): ",
          out.witnesses.size(), out.region.name, search_words);
      std::vector<std::string> tokens;
      for (const DecouplingWitness& w : out.witnesses) tokens.push_back(StateToken(net, w.state) + " (" + w.kind + ")");
      for (size_t k = 0; k < tokens.size(); ++k) r += (k ? ", " : "") + tokens[k];
      r += ".\n";
      const DecouplingWitness& w = out.witnesses.front();
      r += "  Example: " + w.explanation + "\n  x = [";
      for (int k = 0; k < w.x.size(); ++k) r += fmt::format("{}{:.5f}", k ? " " : "", w.x(k));
      r += "]\n";
      std::string add;
      for (size_t k = 0; k < out.witnesses.size(); ++k) add += (k ? "," : "") + StateToken(net, out.witnesses[k].state);
      r += "  Sensors that would remove these witnesses: " + add +
           " (necessary, not sufficient: rerun certify with them).\n";
    } else if (out.summary.status == DesignStatus::kInfeasible) {
      r += fmt::format("\nNo decoupled state in region '{}' ({}).\n", out.region.name, search_words);
    }
    if (request.witness_options.exhaustive && !none_tokens.empty())
      r += fmt::format(
          "  No decoupling witness exists for {} ({} proved by the pattern enumeration alone, {} by the LPs): "
          "these states do not decouple anywhere in the region.\n",
          none_tokens, proved_none, no_regime);
  }
  return out;
}

}  // namespace rampart::design
