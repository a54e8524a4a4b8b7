// `rampart layout`'s report and output files: every evaluated layout, the best per K and
// the front, the winner's scenario and gain file (docs/sweeps.md, "Layout planning").
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "layout_planner.h"
#include "rampart/design/certify.h"
#include "rampart/design/gain_file.h"
#include "rampart/model/output.h"
#include "rampart/model/protocol_run.h"
#include "rampart/verify/figures.h"

namespace rampart::cli {

std::string LayoutPlanner::Headline(const Evaluation& e) const {
  if (e.mu < 0) return "certified on no region";
  if (o_.objective != "componentwise")
    return fmt::format("coverage {:.1f}%, mu {:.5f} on {}", 100.0 * e.coverage, e.mu, e.region);
  return fmt::format("componentwise coverage {:.1f}% at {:g} veh/km (congested steps {:.1f}%), mean bound {:.1f} veh/km, "
                     "mu {:.5f} on {}",
                     100.0 * e.coverage, o_.claim_level, 100.0 * e.congested_share, e.mean_bound, e.mu, e.region);
}

int LayoutPlanner::ComponentwiseSteps() const { return o_.steps > 0 ? o_.steps : std::max(1, context_.scenario.steps); }

std::string LayoutPlanner::Report() {
  std::string out;
  out += fmt::format("layout planning: scenario '{}', {} candidate site(s), K in [{}, {}], formulation {}, alpha {}, "
                     "objective {}\n",
                     context_.scenario.name, candidates_.size(), k_min_, k_max_, o_.formulation, o_.alpha, o_.objective);
  if (o_.objective == "rmse")
    out += fmt::format("  rmse: the certified observer's RMSE (paper's definition) on the protocol's training run "
                       "(seed {}), the layout's new sites at their kind's longest period\n",
                       context_.scenario.estimation.training_seed);
  if (o_.objective == "componentwise")
    out += fmt::format("  componentwise: the plain observer's componentwise bound (theorem C{}) along {} protocol runs x "
                       "{} steps (protocol seeds of verify --seed 1), a claim where max_i b_i[k] <= {:g} veh/km; gain "
                       "radius {}, the layout's new sites at their kind's longest period\n",
                       o_.componentwise_window > 0 ? fmt::format(", windows of {} steps", o_.componentwise_window) : ", one step",
                       o_.runs, ComponentwiseSteps(), o_.claim_level,
                       o_.gain_radius < 0 ? "dense" : std::to_string(o_.gain_radius));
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
  const bool rmse = o_.objective == "rmse", cw = o_.objective == "componentwise";
  out += rmse ? "\n  K  best coverage  mu        rmse      region        method    layout\n"
         : cw ? "\n  K  componentwise coverage  congested  mean bound  mu        region        method    layout\n"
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
    if (cw) {
      out += fmt::format("  {:>2} {:>21.1f}%  {:>8.1f}%  {:>10}  {:<9} {:<13} {:<9} {}{}\n", k, 100.0 * best->coverage,
                         100.0 * std::max(0.0, best->congested_share),
                         best->mean_bound >= 0 ? fmt::format("{:.2f}", best->mean_bound) : "-",
                         best->mu >= 0 ? fmt::format("{:.5f}", best->mu) : "-", best->region.empty() ? "-" : best->region,
                         best->method, Tokens(best->layout), front ? "  <- front" : "");
      continue;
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
    if (cw)
      out += fmt::format("\n  the scenario's own layout ({} sensors: {}): {}\n", own.size(), Tokens(own), Headline(e));
    else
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

void LayoutPlanner::WriteOutputs(const std::string& report) {
  std::filesystem::create_directories(o_.out_dir);
  const std::filesystem::path dir = o_.out_dir;
  const bool cw = o_.objective == "componentwise";
  const auto cw_cells = [&](const Evaluation& e) {
    return !cw ? std::string()
               : fmt::format(",{},{}", e.mean_bound >= 0 ? fmt::format("{:.8g}", e.mean_bound) : "",
                             e.congested_share >= 0 ? fmt::format("{:.6f}", e.congested_share) : "");
  };
  const std::string cw_header = cw ? ",mean_bound_veh_per_km,congested_claim_share" : "";
  std::string csv = "layout,num_sensors,method,coverage,mu,rmse" + cw_header + ",region";
  for (const std::string& r : region_specs_) csv += ",status " + std::filesystem::path(r).filename().string();
  csv += "\n";
  for (const Layout& l : order_) {
    const Evaluation& e = seen_.at(l);
    csv += fmt::format("\"{}\",{},{},{:.6f},{},{}{},{}", Tokens(l), l.size(), e.method, e.coverage,
                       e.mu >= 0 ? fmt::format("{:.8g}", e.mu) : "", e.rmse >= 0 ? fmt::format("{:.8g}", e.rmse) : "",
                       cw_cells(e), e.region);
    for (const std::string& s : e.statuses) csv += ",\"" + s.substr(0, s.find('"')) + "\"";
    csv += "\n";
  }
  model::WriteFileAtomically(dir / "evaluations.csv", csv);
  std::string front = "num_sensors,coverage,mu,rmse" + cw_header + ",layout\n";
  const Evaluation* winner = nullptr;
  for (int k = k_min_; k <= k_max_; ++k) {
    const Evaluation* best = nullptr;
    for (const auto& [l, e] : seen_)
      if (static_cast<int>(l.size()) == k && (!best || Better(e, *best))) best = &e;
    if (!best || best->mu < 0) continue;
    front += fmt::format("{},{:.6f},{:.8g},{}{},\"{}\"\n", k, best->coverage, best->mu,
                         best->rmse >= 0 ? fmt::format("{:.8g}", best->rmse) : "", cw_cells(*best), Tokens(best->layout));
    if (!winner || Better(*best, *winner)) winner = best;
  }
  model::WriteFileAtomically(dir / "front.csv", front);
  model::WriteFileAtomically(dir / "report.txt", report);
  const std::string gp =
      "set terminal pngcairo size 900,560\nset output 'front.png'\nset datafile separator ','\n"
      "set xlabel 'sensors K'\nset ylabel 'mu (certified)'\nset y2label '" +
      std::string(cw ? "componentwise coverage" : "certified coverage") + " [%]'\n"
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
  // Weighted, the gain is designed on the winner's scenario (its weights are its sensors');
  // componentwise too, so that the gain file's scenario is the one its coverage ran on.
  const bool own_context = !o_.weights_from.empty() || cw;
  const design::DesignContext winner_context = own_context ? design::MakeDesignContext(own) : context_;
  // The request a layout's certify item solves (sweep::MakeDesignRequest), on the winner.
  const design::DesignOutcome outcome = design::RunDesign(
      winner_context, sweep::MakeDesignRequest(DesignSpec(), Item(0, winner->layout, winner->region), winner_context));
  if (outcome.summary.is_certified()) {
    design::WriteGainFile(outcome.gains, (dir / "winner_gains.json").string());
    const std::string scores =
        cw ? Headline(*winner)
           : fmt::format("coverage {:.1f}%, mu {:.5f}{} on {}", 100.0 * winner->coverage, winner->mu,
                         winner->rmse >= 0 ? fmt::format(", training RMSE {:.5f}", winner->rmse) : "", winner->region);
    std::cout << fmt::format("winner: {} sensors ({}), {}: {}/winner_scenario.json, {}/winner_gains.json\n",
                             winner->layout.size(), Tokens(winner->layout), scores, dir.string(), dir.string());
  }
}


}  // namespace rampart::cli
