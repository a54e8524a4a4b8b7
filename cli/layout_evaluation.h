// `rampart layout`'s evaluations: one evaluated layout, the orders that rank layouts and
// regions, and the report of the verdicts (cli/cmd_layout.cc; docs/sweeps.md, "Layout
// planning").
#pragma once

#include <algorithm>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace rampart::cli {

using Layout = std::vector<int>;  // sorted state indices

struct Evaluation {
  Layout layout;
  std::string method;
  double coverage = 0.0;
  double mu = -1.0;          ///< < 0: certified on no region
  double rmse = -1.0;        ///< objective rmse: the observer's on the training run (< 0: none)
  /// Objective componentwise: `coverage` is the componentwise bound's coverage at the claim
  /// level under the protocol; its mean max_i b_i [veh/km] and the share of the congested
  /// steps with a claim (< 0: none).
  double mean_bound = -1.0;
  double congested_share = -1.0;
  std::string region;        ///< the region of the coverage (and of mu, rmse)
  std::vector<std::string> statuses;  ///< per region
};

inline bool Better(const Evaluation& a, const Evaluation& b, const std::string& objective) {
  if (objective == "coverage" && a.coverage != b.coverage) return a.coverage > b.coverage;
  if (objective == "componentwise") {
    // Certified, then the larger componentwise coverage, then the smaller mean bound.
    if ((a.mu >= 0) != (b.mu >= 0)) return a.mu >= 0;
    if (a.coverage != b.coverage) return a.coverage > b.coverage;
    if (a.mean_bound != b.mean_bound) return a.mean_bound >= 0 && (b.mean_bound < 0 || a.mean_bound < b.mean_bound);
  }
  if ((a.mu >= 0) != (b.mu >= 0)) return a.mu >= 0;
  if (objective == "rmse" && a.rmse != b.rmse) return a.rmse >= 0 && (b.rmse < 0 || a.rmse < b.rmse);
  if (objective != "coverage" && a.coverage != b.coverage) return a.coverage > b.coverage;
  if (a.mu != b.mu) return a.mu < b.mu;
  return a.layout < b.layout;
}

// Whether a certified region's scores `r` (coverage, mu, rmse, mean bound) replace those of
// the region chosen so far for the layout, `e`.
inline bool BetterRegion(const Evaluation& e, const Evaluation& r, const std::string& objective) {
  if (e.mu < 0) return true;
  if (objective == "rmse" && r.rmse != e.rmse) return r.rmse < e.rmse;
  if (objective == "componentwise" && r.coverage == e.coverage && r.mean_bound != e.mean_bound)
    return r.mean_bound < e.mean_bound;
  return r.coverage > e.coverage || (r.coverage == e.coverage && r.mu < e.mu);
}

// A row's message without the design's headline: for a failed row the solver's status,
// iteration, final measures and message (design::NoConclusionReason).
inline std::string Reason(const nlohmann::ordered_json& message) {
  std::string m = message.is_string() ? message.get<std::string>() : std::string();
  const std::string tag = "reached no conclusion: ";
  const size_t at = m.find(tag);
  return at == std::string::npos ? m : m.substr(at + tag.size());
}

// The verdicts of the certify runs, then every (layout, region) pair that reached none,
// named by its difference to the scenario's own layout, with the solver's reason.
inline std::string VerdictReport(const std::vector<Layout>& order, const std::map<Layout, Evaluation>& seen,
                                 const std::vector<std::string>& region_specs, const Layout& own,
                                 const std::function<std::string(const Layout&)>& tokens) {
  std::map<std::string, int> count;
  std::string lines;
  for (const Layout& l : order)
    for (size_t q = 0; q < region_specs.size(); ++q) {
      const std::string& s = seen.at(l).statuses[q];
      const std::string kind = s.substr(0, s.find(':'));
      ++count[kind];
      if (kind != "failed" && kind != "error") continue;
      Layout out, in;
      std::set_difference(own.begin(), own.end(), l.begin(), l.end(), std::back_inserter(out));
      std::set_difference(l.begin(), l.end(), own.begin(), own.end(), std::back_inserter(in));
      std::string diff;
      if (out.empty() && in.empty()) {
        diff = "the scenario's own layout";
      } else if (out.size() + in.size() > 6) {
        diff = tokens(l);
      } else {
        if (!out.empty()) diff = "-" + tokens(out);
        if (!in.empty()) diff += (diff.empty() ? "+" : " +") + tokens(in);
      }
      lines += fmt::format("    {} on {}: {}\n", diff, region_specs[q], s);
    }
  std::string text = "  verdicts:";
  for (const auto& [kind, k] : count) text += fmt::format(" {} {},", k, kind == "witness" ? "settled by the witness bound" : kind);
  text.back() = '\n';
  if (count["failed"] + count["error"] > 0)
    text += fmt::format("  {} (layout, region) pair(s) reached no verdict, neither certified nor refuted (layout as its "
                        "difference to the scenario's own):\n",
                        count["failed"] + count["error"]) + lines;
  return text;
}

}  // namespace rampart::cli
