// `rampart layout`'s planner: the options, the searches (cli/cmd_layout.cc) and the
// report and outputs (cli/layout_outputs.cc). docs/sweeps.md, "Layout planning".
#pragma once

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "layout_evaluation.h"
#include "parallel_session.h"
#include "rampart/design/context.h"
#include "rampart/sweep/sweep.h"
#include "sweep_cli.h"

namespace rampart::cli {

/// `rampart layout`'s options (registered in cli/cmd_layout.cc, defaults there for the
/// componentwise objective).
struct LayoutCliOptions {
  std::string scenario;
  std::string regions = "uncongested";
  std::string formulation = "multiplier";
  double alpha = 0.05;
  std::string candidates = "all";
  std::string must_keep;
  std::string forbidden;
  int k_min = 0, k_max = 0, budget = 0;
  std::string methods = "witness,backward,forward,swap";
  int swap_evaluations = 60;
  std::string out_dir = "layout-output";
  std::string objective = "coverage";
  std::string weights_from;  ///< "protocol": every design weighted by its layout's training run
  int weights_horizon = 0;
  int p_bandwidth = -1;  ///< structured designs (rampart design --p-bandwidth), -1: dense P
  int gain_radius = -1;  ///< local gains (rampart design --gain-radius), -1: dense gains
  int solver_max_iterations = 0;  ///< > 0: the SDP solver's iteration limit
  /// Objective componentwise: protocol runs and steps per layout (0: the scenario's steps),
  /// the claim level [veh/km] (rampart verify --protocol --componentwise).
  int runs = 10;
  int steps = 0;
  double claim_level = 20.0;
  int componentwise_window = 10;  ///< rampart verify --componentwise-window
  SweepRunOptions run;
};

class LayoutPlanner {
 public:
  LayoutPlanner(const LayoutCliOptions& o, ParallelSession& session);

  // Loaded once: the scenario, the regions' coverage shares, the candidate set.
  void Prepare();
  int Run();

 private:
  bool Better(const Evaluation& a, const Evaluation& b) const { return cli::Better(a, b, o_.objective); }
  std::string Tokens(const Layout& l) const {
    std::string s;
    for (int j : l) s += (s.empty() ? "" : ",") + design::StateToken(net(), j);
    return s;
  }
  const model::Network& net() const { return context_.scenario.network; }
  Layout ParseStates(const std::string& list, const std::string& field) const;
  /// The sweep spec every layout's certify item runs in (and the winner's design).
  sweep::SweepSpec DesignSpec() const;
  /// Layout l's certify item on region r.
  sweep::SweepItem Item(int index, const Layout& l, const std::string& r) const;
  /// Evaluates the layouts not seen yet (one sweep batch), returns all of them.
  std::vector<Evaluation> Evaluate(const std::vector<Layout>& layouts, const std::string& method);
  /// A certified row's scores (coverage: the region's share, or the componentwise coverage).
  Evaluation Scores(const nlohmann::ordered_json& row, double share) const;
  /// "coverage 51.5%, mu 0.67050" (componentwise: with the mean bound and congested share).
  std::string Headline(const Evaluation& e) const;
  int ComponentwiseSteps() const;
  const Evaluation* Best(const std::vector<Evaluation>& evals) const;
  void WitnessBound();
  /// The states with a witness in region r that layout l does not measure.
  Layout UnmeasuredForced(const Layout& l, const std::string& r) const {
    Layout out;
    const auto it = forced_.find(r);
    if (it == forced_.end()) return out;
    std::set_difference(it->second.begin(), it->second.end(), l.begin(), l.end(), std::back_inserter(out));
    return out;
  }
  void Backward();
  void Forward();
  void Swaps();
  std::string Report();
  void WriteOutputs(const std::string& report);
  bool OutOfTime() const {
    return o_.run.max_time_seconds > 0 &&
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() > o_.run.max_time_seconds;
  }

  const LayoutCliOptions& o_;
  ParallelSession& session_;
  design::DesignContext context_;
  std::vector<std::string> region_specs_;
  std::vector<double> shares_;
  Layout candidates_, must_, forbidden_;
  int k_min_ = 0, k_max_ = 0;
  std::map<Layout, Evaluation> seen_;
  std::vector<Layout> order_;  // evaluation order
  std::map<std::string, Layout> forced_;  // region -> states with a witness
  std::map<std::string, std::string> witness_notes_;
  std::vector<std::string> notes_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  int batches_ = 0;
  int certify_runs_ = 0;
  double sweep_seconds_ = 0.0;
};

}  // namespace rampart::cli
