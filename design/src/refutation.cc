// The refutation and witness paragraphs of a design that is not certified
// (include/rampart/design/certify.h, FormatRefutation): prose only, from the outcome's data.
#include <string>
#include <vector>

#include <fmt/format.h>

#include "rampart/design/certify.h"

namespace rampart::design {
namespace {

/// What the witness search established (docs/lmi-derivations.md, "Witnesses: what the
/// search guarantees"), as the paragraphs that follow the headline.
std::string FormatWitnessSearch(const DesignOutcome& out, const model::Network& net) {
  std::string r;
  int proved_none = 0, no_regime = 0, sampled = 0;
  std::string none_tokens, sampled_tokens, undecided_tokens;
  for (const StateWitnessSearch& s : out.witness_search) {
    if (s.outcome == WitnessOutcome::kNotDecided)
      undecided_tokens += (undecided_tokens.empty() ? "" : ",") + StateToken(net, s.state);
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
                                sampled_tokens, out.witness_samples);
  if (!out.witness_exhaustive) search_words = fmt::format("sampled, {} samples", out.witness_samples);
  if (!out.witnesses.empty()) {
    r += fmt::format(
        "\nWhy (the region's regimes): {} unmeasured state(s) decouple in some regime of region '{}' ({}): ",
        out.witnesses.size(), out.witness_region, search_words);
    std::vector<std::string> tokens;
    for (const DecouplingWitness& w : out.witnesses) tokens.push_back(StateToken(net, w.state) + " (" + w.kind + ")");
    for (size_t k = 0; k < tokens.size(); ++k) r += (k ? ", " : "") + tokens[k];
    r += ".\n  Each witness's regime (the active branches of the nodes that read the state; theorem W of "
         "docs/lmi-derivations.md: no certificate of decrease exists on a region that contains one):\n";
    for (const DecouplingWitness& w : out.witnesses)
      r += fmt::format("    {} at {:.5f} veh/m: {}\n", StateToken(net, w.state), w.x(w.state), w.active_branches);
    const DecouplingWitness& w = out.witnesses.front();
    r += "  Example: " + w.explanation + "\n  x = [";
    for (int k = 0; k < w.x.size(); ++k) r += fmt::format("{}{:.5f}", k ? " " : "", w.x(k));
    r += "]\n";
    std::string add;
    for (size_t k = 0; k < out.witnesses.size(); ++k) add += (k ? "," : "") + StateToken(net, out.witnesses[k].state);
    r += "  Sensors that would remove these witnesses: " + add +
         " (necessary, not sufficient: rerun certify with them).\n";
  } else if (out.summary.status == DesignStatus::kInfeasible) {
    r += fmt::format("\nNo decoupled state in region '{}' ({}).\n", out.witness_region, search_words);
  }
  if (!undecided_tokens.empty())
    r += fmt::format("  The time limit ({:g} s) ended the witness search: not decided (no claim either way): {}.\n",
                     out.witness_time_limit_seconds, undecided_tokens);
  if (out.witness_exhaustive && !none_tokens.empty())
    r += fmt::format(
        "  No decoupling witness exists for {} ({} proved by the pattern enumeration alone, {} by the LPs): "
        "these states do not decouple anywhere in the region.\n",
        none_tokens, proved_none, no_regime);
  return r;
}

}  // namespace

std::string FormatRefutation(const DesignOutcome& out) {
  if (out.summary.is_certified()) return "";
  const model::Network& net = out.network;
  // The headline, in the layout's terms.
  const std::string layout_words = fmt::format("{} sensors ({}) for {} states", out.layout.NumSensors(),
                                               FormatSensorList(out.layout), net.NumStates());
  std::string r;
  if (out.summary.status == DesignStatus::kInfeasible) {
    r = fmt::format(
        "Refuted: no observer gain has a certificate of Theorem 1 ({} formulation, alpha = {}) for {} on region "
        "'{}'. The SDP solver reports the LMIs infeasible; its infeasibility certificate (a dual ray Y >= 0 with "
        "tr(F_i Y) = 0 and tr(F_0 Y) > 0), checked on its own: {}.\n",
        out.formulation_name, out.alpha, layout_words, out.region.name, out.summary.ray.Report());
  } else if (out.summary.status == DesignStatus::kRecheckFailed) {
    r = fmt::format(
        "Not certified: {}. The numbers violate LMI 1 or 2 (see the certificate blocks); rampart writes no gain "
        "file.\n",
        out.summary.message);
  } else {
    r = "No conclusion: " + out.summary.message + "\n";
  }
  if (!out.witnesses_searched) return r;
  if (out.undetectable.found) r += "\nWhy (A and the layout): " + out.undetectable.explanation + "\n";
  return r + FormatWitnessSearch(out, net);
}

}  // namespace rampart::design
