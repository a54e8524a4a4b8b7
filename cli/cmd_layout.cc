// `rampart layout`: choose K sensor sites out of a candidate set, objective certified
// coverage, mu or the observer's estimation RMSE on the protocol's training run, with
// the witness lower bound, greedy backward and forward, and a local search with swaps;
// every evaluation goes through the sweep runner (threads or MPI ranks). docs/sweeps.md
// "Layout planning".
//
// Certified coverage of a layout: the largest share, over the given regions on which the
// layout certifies, of the scenario's own simulated steps whose state lies in the region
// (the region-based certificate; 0 when it certifies on none). mu is the certificate's
// on that region. Objective coverage: larger coverage, then smaller mu; mu: certified,
// then smaller mu, then larger coverage; rmse: certified, then the smaller training-run
// RMSE of the gain (the certified region whose gain estimates best), then coverage, mu.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "design_cli.h"
#include "layout_evaluation.h"
#include "parallel_session.h"
#include "rampart/cli/exit_codes.h"
#include "rampart/design/certify.h"
#include "rampart/design/context.h"
#include "rampart/design/gain_file.h"
#include "rampart/design/noise_weights.h"
#include "rampart/design/witness.h"
#include "rampart/model/input_error.h"
#include "rampart/model/output.h"
#include "rampart/model/protocol_run.h"
#include "rampart/model/simulator.h"
#include "rampart/model/weights_horizon.h"
#include "rampart/verify/figures.h"
#include "rampart/sweep/sweep.h"
#include "sweep_cli.h"

namespace rampart::cli {
namespace {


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
  SweepRunOptions run;
};

class Planner {
 public:
  Planner(const LayoutCliOptions& o, ParallelSession& session) : o_(o), session_(session) {
    context_ = LoadContext(o.scenario);
  }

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

Layout Planner::ParseStates(const std::string& list, const std::string& field) const {
  Layout out;
  if (list.empty()) return out;
  const model::SensorLayout l = design::ParseSensorList(list, net());
  try {
    l.Validate(net(), field);
  } catch (const InputError& e) {
    throw InputError(field, "", e.detail());
  }
  out = l.StateIndices(net());
  std::sort(out.begin(), out.end());
  return out;
}

void Planner::Prepare() {
  const int n = net().NumStates();
  // Regions and the share of the scenario's simulated steps in each.
  std::string spec = o_.regions;
  for (size_t start = 0; start <= spec.size();) {
    const size_t comma = std::min(spec.find(',', start), spec.size());
    const std::string r = spec.substr(start, comma - start);
    if (!r.empty()) region_specs_.push_back(r);
    start = comma + 1;
  }
  if (region_specs_.empty()) throw InputError("--regions", "", "at least one region (full, uncongested or a file)");
  if (!o_.weights_from.empty() && !context_.scenario.estimation.present)
    throw InputError("--weights-from", "", "a scenario with an estimation section (the weights come from its training run)",
                     context_.scenario.source);
  if (o_.objective == "rmse" && !context_.scenario.estimation.present)
    throw InputError("--objective", "", "a scenario with an estimation section (rmse scores on its training run)",
                     context_.scenario.source);
  const model::ActmModel model(net());
  const model::Simulation sim = model::Simulate(context_.scenario);
  for (const std::string& r : region_specs_) {
    if (r != "full" && r != "uncongested" && !std::filesystem::is_regular_file(r))
      throw InputError("--regions", "", "full, uncongested or an existing region file", r);
    const model::Region region = design::MakeRegionForProfile(r, model, context_);
    int inside = 0;
    model::StepInputs in = context_.inputs;
    for (int k = 0; k <= sim.NumSteps(); ++k) {
      sim.inputs.Get(std::min(k, sim.NumSteps() - 1), &in);
      inside += model.InRegion(region, sim.states.col(k), in) ? 1 : 0;
    }
    shares_.push_back(static_cast<double>(inside) / (sim.NumSteps() + 1));
  }
  Layout all(n);
  for (int j = 0; j < n; ++j) all[j] = j;
  candidates_ = o_.candidates == "all" ? all : ParseStates(o_.candidates, "--candidates");
  must_ = ParseStates(o_.must_keep, "--must-keep");
  forbidden_ = ParseStates(o_.forbidden, "--forbidden");
  Layout c;
  std::set_difference(candidates_.begin(), candidates_.end(), forbidden_.begin(), forbidden_.end(), std::back_inserter(c));
  candidates_ = c;
  for (int j : must_) {
    if (std::find(forbidden_.begin(), forbidden_.end(), j) != forbidden_.end())
      throw InputError("--must-keep", "", "no site that is also forbidden", design::StateToken(net(), j));
    if (!std::binary_search(candidates_.begin(), candidates_.end(), j))
      throw InputError("--must-keep", "", "sites among the candidates", design::StateToken(net(), j));
  }
  const int nc = static_cast<int>(candidates_.size());
  k_min_ = o_.k_min > 0 ? o_.k_min : std::max<int>(1, static_cast<int>(must_.size()));
  k_max_ = o_.k_max > 0 ? o_.k_max : nc;
  if (o_.budget > 0) k_max_ = std::min(k_max_, o_.budget);
  if (k_max_ > nc) throw InputError("--k-max", "", fmt::format("at most the {} candidate sites", nc), std::to_string(k_max_));
  if (k_min_ > k_max_ || k_min_ < static_cast<int>(must_.size()))
    throw InputError("--k-min", "", fmt::format("must-keep size {} <= k-min <= k-max {}", must_.size(), k_max_),
                     std::to_string(k_min_));
  CheckGainRadiusFormulation(o_.gain_radius, o_.formulation);
}

sweep::SweepSpec Planner::DesignSpec() const {
  sweep::SweepSpec spec;
  spec.source = "layout";
  // Objective rmse: each certified gain is scored on the protocol's training run.
  spec.task = o_.objective == "rmse" ? sweep::SweepTask::kEstimate : sweep::SweepTask::kCertify;
  spec.estimate.run = "training";
  spec.design.find_witnesses = false;
  spec.design.weights_from = o_.weights_from;
  spec.design.weights_horizon = o_.weights_horizon;
  spec.design.p_bandwidth = o_.p_bandwidth;
  spec.design.gain_radius = o_.gain_radius;
  spec.design.solver_max_iterations = o_.solver_max_iterations;
  return spec;
}

sweep::SweepItem Planner::Item(int index, const Layout& l, const std::string& r) const {
  sweep::SweepItem item;
  item.index = index;
  item.scenario = o_.scenario;
  item.layout = Tokens(l);
  item.region = r;
  item.formulation = o_.formulation;
  item.alpha = o_.alpha;
  item.seed = verify::RunSeed(1, item.index);
  return item;
}

std::vector<Evaluation> Planner::Evaluate(const std::vector<Layout>& layouts, const std::string& method) {
  std::vector<Layout> fresh;
  for (const Layout& l : layouts)
    if (!seen_.count(l) && std::find(fresh.begin(), fresh.end(), l) == fresh.end()) fresh.push_back(l);
  if (!fresh.empty()) {
    sweep::SweepSpec spec = DesignSpec();
    // A layout that leaves a state with a decoupling witness in region r unmeasured
    // cannot certify on r (docs/lmi-derivations.md, "Witnesses"): no certify run.
    std::vector<std::vector<int>> item_of(fresh.size(), std::vector<int>(region_specs_.size(), -1));
    for (size_t f = 0; f < fresh.size(); ++f)
      for (size_t q = 0; q < region_specs_.size(); ++q) {
        const Layout& l = fresh[f];
        const std::string& r = region_specs_[q];
        if (!UnmeasuredForced(l, r).empty()) continue;
        item_of[f][q] = static_cast<int>(spec.items.size());
        spec.items.push_back(Item(static_cast<int>(spec.items.size()), l, r));
      }
    SweepRunOptions run = o_.run;
    run.max_time_seconds = 0.0;  // a batch always completes; the limit is checked between batches
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    if (!spec.items.empty()) {
      const SweepOutcome outcome = RunSweepOnSession(session_, spec, "", run);
      ++batches_;
      sweep_seconds_ += outcome.seconds;
      std::string text;
      if (session_.is_root()) text = nlohmann::ordered_json(outcome.rows).dump();
      session_.Broadcast(&text);
      rows = nlohmann::ordered_json::parse(text);
    }
    certify_runs_ += static_cast<int>(spec.items.size());
    const size_t nr = region_specs_.size();
    for (size_t f = 0; f < fresh.size(); ++f) {
      Evaluation e;
      e.layout = fresh[f];
      e.method = method;
      for (size_t r = 0; r < nr; ++r) {
        if (item_of[f][r] < 0) {
          e.statuses.push_back("witness: " + Tokens(UnmeasuredForced(fresh[f], region_specs_[r])) + " unmeasured");
          continue;
        }
        const auto& row = rows.at(item_of[f][r]);
        const std::string status = row["status"].get<std::string>();
        e.statuses.push_back(status == "error" || status == "failed" ? status + ": " + Reason(row["message"]) : status);
        if (status != "certified") continue;
        const double mu = row["mu"].get<double>();
        const double rmse = row.contains("rmse") && row["rmse"].is_number() ? row["rmse"].get<double>() : -1.0;
        // The largest share among the certified regions, then the smallest mu (objective
        // rmse: the region whose gain estimates best).
        if (BetterRegion(e, shares_[r], mu, rmse, o_.objective)) {
          e.coverage = shares_[r];
          e.mu = mu;
          e.rmse = rmse;
          e.region = region_specs_[r];
        }
      }
      seen_[e.layout] = e;
      order_.push_back(e.layout);
    }
  }
  std::vector<Evaluation> out;
  for (const Layout& l : layouts) out.push_back(seen_.at(l));
  return out;
}

const Evaluation* Planner::Best(const std::vector<Evaluation>& evals) const {
  const Evaluation* best = nullptr;
  for (const Evaluation& e : evals)
    if (!best || Better(e, *best)) best = &e;
  return best;
}

void Planner::WitnessBound() {
  // A state with a decoupling witness in region R is measured by every layout that
  // certifies on R (docs/lmi-derivations.md, "Witnesses"): the forced states.
  const model::ActmModel model(net());
  const int n = net().NumStates();
  std::vector<int> all(n);
  for (int j = 0; j < n; ++j) all[j] = j;
  for (const std::string& r : region_specs_) {
    const model::Region region = design::MakeRegionForProfile(r, model, context_);
    design::WitnessSearchOptions wo;
    std::vector<design::StateWitnessSearch> search;
    const std::vector<design::DecouplingWitness> w =
        design::FindDecouplingWitnesses(model, context_.inputs, region, all, wo, &search);
    Layout forced;
    for (const auto& x : w) forced.push_back(x.state);
    std::sort(forced.begin(), forced.end());
    forced.erase(std::unique(forced.begin(), forced.end()), forced.end());
    int sampled = 0;
    for (const auto& s : search) sampled += s.outcome == design::WitnessOutcome::kNotExhaustive;
    forced_[r] = forced;
    Layout outside;
    for (int j : forced)
      if (!std::binary_search(candidates_.begin(), candidates_.end(), j)) outside.push_back(j);
    Layout bound = forced;
    for (int j : must_)
      if (!std::binary_search(bound.begin(), bound.end(), j)) bound.push_back(j);
    std::string note = fmt::format("region {}: {} forced state(s) ({}), lower bound K >= {}{}", r, forced.size(),
                                   forced.empty() ? "none" : Tokens(forced), bound.size(),
                                   sampled ? fmt::format(" ({} state(s) sampled, not exhaustive)", sampled) : "");
    if (!outside.empty()) note += fmt::format("; forced but not candidates: {}: no candidate layout certifies there", Tokens(outside));
    witness_notes_[r] = note;
  }
}

void Planner::Backward() {
  Layout current = candidates_;
  Evaluate({current}, "backward");
  while (static_cast<int>(current.size()) > k_min_ && !OutOfTime()) {
    std::vector<Layout> next;
    for (int j : current) {
      if (std::binary_search(must_.begin(), must_.end(), j)) continue;
      Layout l;
      for (int i : current)
        if (i != j) l.push_back(i);
      next.push_back(l);
    }
    if (next.empty()) break;
    const std::vector<Evaluation> evals = Evaluate(next, "backward");
    const Evaluation* best = Best(evals);
    if (best->mu < 0) {
      notes_.push_back(fmt::format("backward: no layout with {} sensors certifies on any region; stopped", current.size() - 1));
      break;
    }
    current = best->layout;
  }
}

void Planner::Forward() {
  // Start from the best certified layout of size k_min seen so far (the scenario's own,
  // when k_min is its size), so that every K up to k_max gets a layout; else from the
  // forced states of the largest-share region that the candidates can serve.
  Layout current = must_;
  const Evaluation* start = nullptr;
  for (const auto& [l, e] : seen_)
    if (static_cast<int>(l.size()) == k_min_ && e.mu >= 0 && std::includes(l.begin(), l.end(), must_.begin(), must_.end()) &&
        (!start || Better(e, *start)))
      start = &e;
  if (start) {
    current = start->layout;
  } else {
    size_t pick = 0;
    for (size_t r = 0; r < region_specs_.size(); ++r)
      if (shares_[r] > shares_[pick]) pick = r;
    for (int j : forced_.count(region_specs_[pick]) ? forced_[region_specs_[pick]] : Layout{})
      if (std::binary_search(candidates_.begin(), candidates_.end(), j)) current.push_back(j);
  }
  std::sort(current.begin(), current.end());
  current.erase(std::unique(current.begin(), current.end()), current.end());
  if (!current.empty()) Evaluate({current}, "forward");
  while (static_cast<int>(current.size()) < k_max_ && !OutOfTime()) {
    std::vector<Layout> next;
    for (int j : candidates_) {
      if (std::binary_search(current.begin(), current.end(), j)) continue;
      Layout l = current;
      l.insert(std::upper_bound(l.begin(), l.end(), j), j);
      next.push_back(l);
    }
    if (next.empty()) break;
    // With no certified layout among them the first in candidate order is taken.
    current = Best(Evaluate(next, "forward"))->layout;
  }
}

void Planner::Swaps() {
  // Local search at each K in range: swap one measured site for one unmeasured
  // candidate while it improves, within --swap-evaluations layouts in all.
  int budget = o_.swap_evaluations;
  for (int k = k_max_; k >= k_min_ && budget > 0 && !OutOfTime(); --k) {
    const Evaluation* start = nullptr;
    for (const auto& [l, e] : seen_)
      if (static_cast<int>(l.size()) == k && (!start || Better(e, *start))) start = &e;
    if (!start || start->mu < 0) continue;
    Evaluation current = *start;
    for (bool improved = true; improved && budget > 0 && !OutOfTime();) {
      improved = false;
      std::vector<Layout> next;
      for (int out : current.layout) {
        if (std::binary_search(must_.begin(), must_.end(), out)) continue;
        for (int in : candidates_) {
          if (std::binary_search(current.layout.begin(), current.layout.end(), in)) continue;
          Layout l;
          for (int i : current.layout)
            if (i != out) l.push_back(i);
          l.insert(std::upper_bound(l.begin(), l.end(), in), in);
          if (!seen_.count(l) && static_cast<int>(next.size()) < budget) next.push_back(l);
        }
      }
      if (next.empty()) break;
      budget -= static_cast<int>(next.size());
      const std::vector<Evaluation> evals = Evaluate(next, "swap");
      const Evaluation* best = Best(evals);
      if (Better(*best, current)) {
        current = *best;
        improved = true;
      }
    }
  }
}

std::string Planner::Report() {
  std::string out;
  out += fmt::format("layout planning: scenario '{}', {} candidate site(s), K in [{}, {}], formulation {}, alpha {}, "
                     "objective {}\n",
                     context_.scenario.name, candidates_.size(), k_min_, k_max_, o_.formulation, o_.alpha, o_.objective);
  if (o_.objective == "rmse")
    out += fmt::format("  rmse: the certified observer's RMSE (paper's definition) on the protocol's training run "
                       "(seed {}), the layout's new sites at their kind's longest period\n",
                       context_.scenario.estimation.training_seed);
  if (!o_.weights_from.empty())
    out += "  designs weighted by each layout's model and reading errors on the training run (--weights-from protocol)\n";
  for (size_t r = 0; r < region_specs_.size(); ++r)
    out += fmt::format("  region {}: {:.1f}% of the scenario's {} simulated steps inside\n", region_specs_[r],
                       100.0 * shares_[r], context_.scenario.steps + 1);
  for (const auto& [r, note] : witness_notes_) out += "  witness bound: " + note + "\n";
  for (const std::string& n : notes_) out += "  " + n + "\n";
  out += fmt::format("  {} layouts evaluated ({} certify runs; {} (layout, region) pairs settled by the witness bound) in {} "
                     "sweep batches, {:.1f} s in the runner\n",
                     seen_.size(), certify_runs_, seen_.size() * region_specs_.size() - certify_runs_, batches_,
                     sweep_seconds_);
  Layout own_layout = context_.scenario.sensors.StateIndices(net());
  std::sort(own_layout.begin(), own_layout.end());
  out += VerdictReport(order_, seen_, region_specs_, own_layout, [this](const Layout& l) { return Tokens(l); });
  // Best per K, then the Pareto front (fewer sensors against coverage and mu).
  const bool rmse = o_.objective == "rmse";
  out += rmse ? "\n  K  best coverage  mu        rmse      region        method    layout\n"
              : "\n  K  best coverage  mu        region        method    layout\n";
  Evaluation best_so_far;
  best_so_far.mu = -1;
  bool have = false;
  for (int k = k_min_; k <= static_cast<int>(candidates_.size()); ++k) {
    const Evaluation* best = nullptr;
    for (const auto& [l, e] : seen_)
      if (static_cast<int>(l.size()) == k && (!best || Better(e, *best))) best = &e;
    if (!best) continue;
    const bool front = best->mu >= 0 && (!have || Better(*best, best_so_far));
    if (front) {
      best_so_far = *best;
      have = true;
    }
    out += fmt::format("  {:>2} {:>9.1f}%  {:<9} {}{:<13} {:<9} {}{}\n", k, 100.0 * best->coverage,
                       best->mu >= 0 ? fmt::format("{:.5f}", best->mu) : "-",
                       !rmse ? "" : fmt::format("{:<9} ", best->rmse >= 0 ? fmt::format("{:.5f}", best->rmse) : "-"),
                       best->region.empty() ? "-" : best->region, best->method, Tokens(best->layout),
                       front ? "  <- front" : "");
  }
  // Where the scenario's own layout sits.
  Layout own = context_.scenario.sensors.StateIndices(net());
  std::sort(own.begin(), own.end());
  if (seen_.count(own)) {
    const Evaluation& e = seen_.at(own);
    out += fmt::format("\n  the scenario's own layout ({} sensors: {}): coverage {:.1f}%, mu {}{}\n", own.size(), Tokens(own),
                       100.0 * e.coverage, e.mu >= 0 ? fmt::format("{:.5f}", e.mu) : "not certified",
                       rmse && e.rmse >= 0 ? fmt::format(", training RMSE {:.5f}", e.rmse) : "");
  }
  // The proof where the witness bound meets the greedy.
  for (const auto& [r, forced] : forced_) {
    size_t bound = forced.size();
    for (int j : must_)
      if (!std::binary_search(forced.begin(), forced.end(), j)) ++bound;
    int smallest = -1;
    for (const auto& [l, e] : seen_)
      for (size_t q = 0; q < region_specs_.size(); ++q)
        if (region_specs_[q] == r && e.statuses[q] == "certified" && (smallest < 0 || static_cast<int>(l.size()) < smallest))
          smallest = static_cast<int>(l.size());
    if (smallest >= 0 && smallest == static_cast<int>(bound))
      out += fmt::format("  proof: on region {} every certified layout measures the {} forced state(s) (and the must-keep "
                         "sites), and a layout with exactly {} sensors certifies: {} is the minimum\n",
                         r, forced.size(), bound, bound);
    else if (smallest >= 0)
      out += fmt::format("  region {}: smallest certified layout found has {} sensors, witness bound {} (gap {})\n", r,
                         smallest, bound, smallest - static_cast<int>(bound));
    else
      out += fmt::format("  region {}: no evaluated layout certifies (witness bound {})\n", r, bound);
  }
  return out;
}

void Planner::WriteOutputs(const std::string& report) {
  std::filesystem::create_directories(o_.out_dir);
  const std::filesystem::path dir = o_.out_dir;
  std::string csv = "layout,num_sensors,method,coverage,mu,rmse,region";
  for (const std::string& r : region_specs_) csv += ",status " + std::filesystem::path(r).filename().string();
  csv += "\n";
  for (const Layout& l : order_) {
    const Evaluation& e = seen_.at(l);
    csv += fmt::format("\"{}\",{},{},{:.6f},{},{},{}", Tokens(l), l.size(), e.method, e.coverage,
                       e.mu >= 0 ? fmt::format("{:.8g}", e.mu) : "", e.rmse >= 0 ? fmt::format("{:.8g}", e.rmse) : "",
                       e.region);
    for (const std::string& s : e.statuses) csv += ",\"" + s.substr(0, s.find('"')) + "\"";
    csv += "\n";
  }
  model::WriteFileAtomically(dir / "evaluations.csv", csv);
  std::string front = "num_sensors,coverage,mu,rmse,layout\n";
  const Evaluation* winner = nullptr;
  for (int k = k_min_; k <= k_max_; ++k) {
    const Evaluation* best = nullptr;
    for (const auto& [l, e] : seen_)
      if (static_cast<int>(l.size()) == k && (!best || Better(e, *best))) best = &e;
    if (!best || best->mu < 0) continue;
    front += fmt::format("{},{:.6f},{:.8g},{},\"{}\"\n", k, best->coverage, best->mu,
                         best->rmse >= 0 ? fmt::format("{:.8g}", best->rmse) : "", Tokens(best->layout));
    if (!winner || Better(*best, *winner)) winner = best;
  }
  model::WriteFileAtomically(dir / "front.csv", front);
  model::WriteFileAtomically(dir / "report.txt", report);
  const std::string gp =
      "set terminal pngcairo size 900,560\nset output 'front.png'\nset datafile separator ','\n"
      "set xlabel 'sensors K'\nset ylabel 'mu (certified)'\nset y2label 'certified coverage [%]'\n"
      "set y2tics\nset ytics nomirror\nset grid\nset key top right\n"
      "set title 'Best certified layout per K (rampart layout)'\n"
      "plot 'front.csv' skip 1 using 1:3 with linespoints lw 2 title 'mu', \\\n"
      "     'front.csv' skip 1 using 1:($2*100) axes x1y2 with linespoints lw 2 title 'coverage'" +
      std::string(o_.objective == "rmse" ? ", \\\n     'front.csv' skip 1 using 1:4 with linespoints lw 2 title 'training RMSE'\n"
                                         : "\n");
  model::WriteFileAtomically(dir / "front.gp", gp);
  const std::string gnuplot = verify::FindOnPath("gnuplot");
  if (!gnuplot.empty()) {
    const std::string cmd = fmt::format("cd '{}' && '{}' front.gp >/dev/null 2>&1", dir.string(), gnuplot);
    if (std::system(cmd.c_str()) != 0) std::cerr << "rampart: warning: gnuplot failed on front.gp\n";
  }
  if (!winner) {
    std::cout << "no certified layout in [" << k_min_ << ", " << k_max_ << "]: no winner written\n";
    return;
  }
  // The winner: a scenario with its sensors (and one protocol period per sensor: kept
  // sites keep theirs, new ones take their kind's) and a certified gain file.
  const model::SensorLayout layout = design::ParseSensorList(Tokens(winner->layout), net());
  const model::Scenario own = model::WithSensorLayout(context_.scenario, layout);
  nlohmann::ordered_json scenario = nlohmann::ordered_json::parse(own.json_text);
  scenario["name"] = context_.scenario.name + "_layout";
  model::WriteFileAtomically(dir / "winner_scenario.json", scenario.dump(2) + "\n");
  // Weighted, the gain is designed on the winner's scenario (its weights are its sensors').
  const bool weighted = !o_.weights_from.empty();
  const design::DesignContext winner_context = weighted ? design::MakeDesignContext(own) : context_;
  // The request a layout's certify item solves (sweep::MakeDesignRequest), on the winner.
  const design::DesignOutcome outcome = design::RunDesign(
      winner_context, sweep::MakeDesignRequest(DesignSpec(), Item(0, winner->layout, winner->region), winner_context));
  if (outcome.summary.is_certified()) {
    design::WriteGainFile(outcome.gains, (dir / "winner_gains.json").string());
    std::cout << fmt::format("winner: {} sensors ({}), coverage {:.1f}%, mu {:.5f}{} on {}: {}/winner_scenario.json, "
                             "{}/winner_gains.json\n",
                             winner->layout.size(), Tokens(winner->layout), 100.0 * winner->coverage, winner->mu,
                             winner->rmse >= 0 ? fmt::format(", training RMSE {:.5f}", winner->rmse) : "",
                             winner->region, dir.string(), dir.string());
  }
}

int Planner::Run() {
  Prepare();
  const auto has = [&](const std::string& m) { return ("," + o_.methods + ",").find("," + m + ",") != std::string::npos; };
  if (has("witness")) WitnessBound();
  // The scenario's own layout, to show where it sits.
  Layout own = context_.scenario.sensors.StateIndices(net());
  std::sort(own.begin(), own.end());
  Evaluate({own}, "scenario");
  if (has("backward")) Backward();
  if (has("forward") && !OutOfTime()) Forward();
  if (has("swap") && !OutOfTime()) Swaps();
  if (OutOfTime()) notes_.push_back("stopped by --max-time-seconds: the table shows what was evaluated");
  if (!session_.is_root()) return kExitSuccess;
  const std::string report = Report();
  std::cout << report;
  WriteOutputs(report);
  std::cout << fmt::format("wrote {}/evaluations.csv, front.csv, front.gp (front.png with gnuplot), report.txt\n", o_.out_dir);
  return kExitSuccess;
}

}  // namespace

void RegisterLayout(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<LayoutCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "layout",
      "Choose K sensor sites out of candidate sites (sections, on-ramps, off-ramps): objective certified coverage "
      "(share of the scenario's simulated steps inside the largest given region the layout certifies on), then mu; "
      "or mu; or the certified observer's RMSE on the scenario's estimation training run. "
      "Witness lower bound, greedy backward and forward, swaps; every evaluation runs through the sweep runner "
      "(threads, or MPI ranks under mpirun/srun). Writes every evaluated layout, the best per K and the Pareto front "
      "(CSV, gnuplot PNG), and the winner as a scenario and a certified gain file. Exit 0, 2 bad input.");
  sub->add_option("--scenario", o->scenario, "scenario JSON file (default: the paper's case study)");
  sub->add_option("--regions", o->regions, "comma-separated regions: full, uncongested, region files (default uncongested)");
  sub->add_option("--formulation", o->formulation, "printed | derived | multiplier (default)")
      ->check(CLI::IsMember({"printed", "derived", "multiplier"}));
  sub->add_option("--alpha", o->alpha, "decay rate (default 0.05)")->check(CLI::Range(1e-9, 1.0 - 1e-9));
  sub->add_option("--candidates", o->candidates, "candidate sites (sensor list) or all (default)");
  sub->add_option("--must-keep", o->must_keep, "sites every layout keeps (sensor list)");
  sub->add_option("--forbidden", o->forbidden, "sites no layout uses (sensor list)");
  sub->add_option("--k-min", o->k_min, "smallest K reported (default: the must-keep size, at least 1)")->check(CLI::Range(0, 100000));
  sub->add_option("--k-max", o->k_max, "largest K (default: all candidates)")->check(CLI::Range(0, 100000));
  sub->add_option("--budget", o->budget, "sensor budget: caps K (the winner has at most this many)")->check(CLI::Range(0, 100000));
  sub->add_option("--methods", o->methods, "comma-separated: witness, backward, forward, swap (default all)");
  sub->add_option("--swap-evaluations", o->swap_evaluations, "layouts the swap search may evaluate in all (default 60)")
      ->check(CLI::Range(0, 100000000));
  sub->add_option("--out-dir", o->out_dir, "output folder (default layout-output)");
  sub->add_option("--objective", o->objective,
                  "coverage (default: certified coverage, then mu) | mu (certified, then mu) | rmse (certified, then the "
                  "observer's RMSE on the scenario's estimation training run; needs an estimation section)")
      ->check(CLI::IsMember({"coverage", "mu", "rmse"}));
  sub->add_option("--weights-from", o->weights_from,
                  "protocol: weight every design's Bw, Dw by its layout's errors on the scenario's estimation training "
                  "run (as `rampart design --weights-from protocol`), so rmse ranks the gains that would be deployed")
      ->check(CLI::IsMember({"protocol"}));
  sub->add_option("--weights-horizon", o->weights_horizon,
                  "with --weights-from: model-error horizon H [steps] (default: the layout's longest sensor period)")
      ->check(CLI::Range(0, 100000));
  AddStructureOptions(sub, &o->p_bandwidth, &o->gain_radius);
  AddSolverIterationsOption(sub, &o->solver_max_iterations);
  AddSweepRunOptions(sub, &o->run);
  sub->callback([o, &result]() {
    ParallelSession session;
    int code = kExitFailure;
    try {
      Planner planner(*o, session);
      code = planner.Run();
    } catch (const std::exception& e) {
      if (session.size() <= 1) throw;
      std::cerr << "rampart: error: " << e.what() << "\n";
      session.Abort(dynamic_cast<const std::invalid_argument*>(&e) ? kExitBadInput : kExitFailure);
    }
    result.exit_code = session.AgreeExitCode(code);
  });
}

}  // namespace rampart::cli
