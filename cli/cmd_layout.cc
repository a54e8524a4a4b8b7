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
// RMSE of the gain (the certified region whose gain estimates best), then coverage, mu;
// componentwise: certified, then the larger coverage of the componentwise bound (theorem
// C, docs/lmi-derivations.md "Componentwise bound") at the claim level along protocol
// runs (the certified region whose gain claims most), then the smaller mean bound, mu.
#include <algorithm>
#include <chrono>
#include <cmath>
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
#include "layout_planner.h"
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

LayoutPlanner::LayoutPlanner(const LayoutCliOptions& o, ParallelSession& session) : o_(o), session_(session) {
  context_ = LoadContext(o.scenario);
}

Layout LayoutPlanner::ParseStates(const std::string& list, const std::string& field) const {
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

void LayoutPlanner::Prepare() {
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
  if (o_.objective == "componentwise") {
    if (!context_.scenario.estimation.present)
      throw InputError("--objective", "",
                       "a scenario with an estimation section (componentwise scores along its protocol's runs)",
                       context_.scenario.source);
    if (!(o_.claim_level > 0) || !std::isfinite(o_.claim_level))
      throw InputError("--claim-level", "", "a number of veh/km > 0", fmt::format("{}", o_.claim_level));
  }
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
  // k-min < 0 (objective componentwise's default): from the scenario's own layout.
  const int own = static_cast<int>(context_.scenario.sensors.StateIndices(net()).size());
  k_min_ = o_.k_min > 0 ? o_.k_min : std::max<int>(o_.k_min < 0 ? own : 1, static_cast<int>(must_.size()));
  k_max_ = o_.k_max > 0 ? o_.k_max : nc;
  if (o_.budget > 0) k_max_ = std::min(k_max_, o_.budget);
  if (k_max_ > nc) throw InputError("--k-max", "", fmt::format("at most the {} candidate sites", nc), std::to_string(k_max_));
  if (k_min_ > k_max_ || k_min_ < static_cast<int>(must_.size()))
    throw InputError("--k-min", "", fmt::format("must-keep size {} <= k-min <= k-max {}", must_.size(), k_max_),
                     std::to_string(k_min_));
  CheckGainRadiusFormulation(o_.gain_radius, o_.formulation);
}

sweep::SweepSpec LayoutPlanner::DesignSpec() const {
  sweep::SweepSpec spec;
  spec.source = "layout";
  // Objectives rmse and componentwise: each certified gain is scored on the protocol's
  // training run, or by its componentwise bound along the protocol's runs.
  const bool scored = o_.objective == "rmse" || o_.objective == "componentwise";
  spec.task = scored ? sweep::SweepTask::kEstimate : sweep::SweepTask::kCertify;
  spec.estimate.run = o_.objective == "componentwise" ? "componentwise" : "training";
  spec.estimate.runs = o_.runs;
  spec.estimate.steps = o_.steps;
  spec.estimate.claim_level_veh_per_km = o_.claim_level;
  spec.estimate.componentwise_window = o_.componentwise_window;
  spec.design.find_witnesses = false;
  spec.design.weights_from = o_.weights_from;
  spec.design.weights_horizon = o_.weights_horizon;
  spec.design.p_bandwidth = o_.p_bandwidth;
  spec.design.gain_radius = o_.gain_radius;
  spec.design.solver_max_iterations = o_.solver_max_iterations;
  return spec;
}

sweep::SweepItem LayoutPlanner::Item(int index, const Layout& l, const std::string& r) const {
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

std::vector<Evaluation> LayoutPlanner::Evaluate(const std::vector<Layout>& layouts, const std::string& method) {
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
        // The largest share among the certified regions, then the smallest mu (objective
        // rmse: the region whose gain estimates best; componentwise: claims most).
        const Evaluation scores = Scores(row, shares_[r]);
        if (BetterRegion(e, scores, o_.objective)) {
          e.coverage = scores.coverage;
          e.mu = scores.mu;
          e.rmse = scores.rmse;
          e.mean_bound = scores.mean_bound;
          e.congested_share = scores.congested_share;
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

Evaluation LayoutPlanner::Scores(const nlohmann::ordered_json& row, double share) const {
  const auto number = [&](const char* key) {
    return row.contains(key) && row[key].is_number() ? row[key].get<double>() : -1.0;
  };
  Evaluation s;
  s.mu = row["mu"].get<double>();
  s.rmse = number("rmse");
  s.coverage = share;
  if (o_.objective == "componentwise") {
    s.coverage = std::max(0.0, number("componentwise_coverage"));
    s.mean_bound = number("mean_bound_veh_per_km");
    const double congested = number("congested_steps");
    s.congested_share = congested > 0 ? number("congested_claim_steps") / congested : 0.0;
  }
  return s;
}

const Evaluation* LayoutPlanner::Best(const std::vector<Evaluation>& evals) const {
  const Evaluation* best = nullptr;
  for (const Evaluation& e : evals)
    if (!best || Better(e, *best)) best = &e;
  return best;
}

void LayoutPlanner::WitnessBound() {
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

void LayoutPlanner::Backward() {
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

void LayoutPlanner::Forward() {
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
    const std::vector<Evaluation> evals = Evaluate(next, "forward");
    const Evaluation& best = *Best(evals);
    Layout added;
    std::set_difference(best.layout.begin(), best.layout.end(), current.begin(), current.end(),
                        std::back_inserter(added));
    current = best.layout;
    if (!o_.run.quiet && session_.is_root())
      std::cerr << fmt::format("layout: forward K {} (+{}): {}\n", current.size(), Tokens(added), Headline(best));
  }
}

void LayoutPlanner::Swaps() {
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

int LayoutPlanner::Run() {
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


void RegisterLayout(CLI::App& app, CommandResult& result) {
  auto o = std::make_shared<LayoutCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "layout",
      "Choose K sensor sites out of candidate sites (sections, on-ramps, off-ramps): objective certified coverage "
      "(share of the scenario's simulated steps inside the largest given region the layout certifies on), then mu; "
      "or mu; or the certified observer's RMSE on the scenario's estimation training run; or the componentwise "
      "bound's coverage along the scenario's estimation protocol. "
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
                  "observer's RMSE on the scenario's estimation training run; needs an estimation section) | "
                  "componentwise (certified, then the coverage of the componentwise bound at --claim-level along --runs "
                  "protocol runs, then the mean bound; needs an estimation section; defaults --gain-radius 0, "
                  "--methods forward from the scenario's own layout)")
      ->check(CLI::IsMember({"coverage", "mu", "rmse", "componentwise"}));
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
  sub->add_option("--runs", o->runs, "objective componentwise: protocol runs per layout (default 10)")
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--steps", o->steps, "objective componentwise: steps per run (default: the scenario's steps)")
      ->check(CLI::Range(0, 100000000));
  sub->add_option("--claim-level", o->claim_level,
                  "objective componentwise: the level [veh/km] at or below which max_i b_i[k] is a claim (default 20)");
  sub->add_option("--componentwise-window", o->componentwise_window,
                  "objective componentwise: the bound also over windows of this many steps (as verify; 0: one step "
                  "only; default 10)")
      ->check(CLI::Range(0, 100000));
  sub->callback([o, sub, &result]() {
    if (o->objective == "componentwise") {
      // Its defaults (docs/decisions.md, "layout --objective componentwise"): local gains,
      // the forward greedy from the scenario's own layout.
      if (sub->count("--gain-radius") == 0) o->gain_radius = 0;
      if (sub->count("--methods") == 0) o->methods = "forward";
      if (sub->count("--k-min") == 0) o->k_min = -1;
    }
    ParallelSession session;
    int code = kExitFailure;
    try {
      LayoutPlanner planner(*o, session);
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
